"""Stage 1 on synthetic flows: LMedS averaging, the SVD basis and the 1-pixel rule for K."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from services.models.motion_basis import (
    MotionBasis,
    choose_k,
    fit_basis,
    lmeds_mean,
    with_floor_noise,
)

GRID = np.stack(np.meshgrid(np.linspace(-1, 1, 7), np.linspace(-1, 1, 7)), axis=-1).reshape(-1, 2)


def _rotation() -> np.ndarray:
    """A sideways flow, the same everywhere (a turn seen by a forward camera)."""
    return np.tile([1.0, 0.0], (len(GRID), 1))


def _translation() -> np.ndarray:
    """An expansion from the image centre, growing towards the bottom (driving forward)."""
    return GRID * (1.0 + GRID[:, 1:2])


def test_lmeds_mean_ignores_thirty_percent_outliers() -> None:
    rng = np.random.default_rng(3)
    true = _translation() * 4.0
    samples = true + rng.normal(0.0, 0.2, (20, len(GRID), 2))
    for window in range(len(GRID)):  # 6 of the 20 samples of every window are wild
        wild = rng.choice(20, size=6, replace=False)
        samples[wild, window] = rng.uniform(-15.0, 15.0, (6, 2))
    samples[0, 5] = np.nan  # a window that failed to match once
    robust = lmeds_mean(samples)
    plain = np.nanmean(samples, axis=0)
    assert np.abs(robust - true).max() < 0.5
    assert np.abs(plain - true).max() > 2.0  # the plain mean is dragged away


def test_svd_recovers_two_known_fields_and_keeps_k_2() -> None:
    rng = np.random.default_rng(5)
    rot, trans = _rotation(), _translation()
    levels = np.array([-2.0, -1.0, 0.0, 1.0, 2.0])
    w_rot = np.repeat(levels, 5) * 3.0  # 25 actions: all pairs of turn and drive levels
    w_trans = np.tile(levels, 5) * 2.0
    flows = w_rot[:, None, None] * rot + w_trans[:, None, None] * trans
    flows += rng.normal(0.0, 0.05, flows.shape)
    basis = fit_basis([f"a{i}" for i in range(25)], flows, GRID)
    assert basis.k == 2
    assert basis.delta_error_px[2] < 1.0 <= basis.delta_error_px[1]
    truth = [f.ravel() / np.linalg.norm(f) for f in (rot, trans)]
    plane = basis.components[:2]
    for field in truth:  # each known field lies in the span of the first two components
        assert np.linalg.norm(plane @ field) > 0.99
    expected = basis.expected_flow_px("a7")
    assert np.abs(expected - flows[7]).max() < 0.3


def test_choose_k_and_round_trip() -> None:
    assert choose_k(np.array([5.0, 1.2, 0.4, 0.3])) == 2
    assert choose_k(np.array([0.5, 0.2])) == 1
    flows = np.random.default_rng(1).normal(size=(25, 49, 2))
    basis = fit_basis([f"a{i}" for i in range(25)], flows, GRID)
    again = MotionBasis.from_bytes(basis.to_bytes())
    assert again.actions == basis.actions and again.k == basis.k
    np.testing.assert_allclose(again.coefficients, basis.coefficients)


def test_floor_noise_is_measured_per_action_and_window_and_kept() -> None:
    """A window that strays or fails to match in the empty arena is known to do so."""
    rng = np.random.default_rng(4)
    flows = np.random.default_rng(1).normal(size=(25, len(GRID), 2))
    basis = fit_basis([f"a{i}" for i in range(25)], flows, GRID)
    samples = basis.expected_flow_px("a3") + rng.normal(0.0, 0.1, (40, len(GRID), 2))
    samples[:, 6] += rng.normal(0.0, 2.0, (40, 2))  # a corner the matcher gets wrong
    samples[:10, 0] = np.nan  # a flat far corner: a quarter of its samples failed
    noisy = with_floor_noise(basis, {"a3": samples})
    noise = noisy.floor_noise("a3")
    assert noise is not None
    assert noise.unmatched[0] == 0.25 and noise.unmatched[1:].max() == 0.0
    assert 1.5 < noise.scale_px[6] / np.sqrt(2) < 2.5  # per axis σ 2 → |r| scale about 2√2
    assert np.median(noise.scale_px) < 0.3
    untried = noisy.floor_noise("a4")
    assert untried is not None and not untried.scale_px.any()
    assert basis.floor_noise("a3") is None
    again = MotionBasis.from_bytes(noisy.to_bytes()).floor_noise("a3")
    assert again is not None
    np.testing.assert_allclose(again.scale_px, noise.scale_px)


def test_a_basis_whose_arrays_do_not_fit_together_is_refused_on_load() -> None:
    flows = np.random.default_rng(1).normal(size=(25, len(GRID), 2))
    basis = fit_basis([f"a{i}" for i in range(25)], flows, GRID)
    short = replace(basis, coefficients=basis.coefficients[:24])
    with pytest.raises(ValueError, match=r"coefficients has shape \(24, 25\), not \(25, 25\)"):
        MotionBasis.from_bytes(short.to_bytes())
    with pytest.raises(ValueError, match="keeps K=0 of 25"):
        MotionBasis.from_bytes(replace(basis, k=0).to_bytes())
