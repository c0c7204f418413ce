"""The forward nets' residuals in play: near where they were seen they correct, far they don't."""

from __future__ import annotations

import numpy as np
import pytest

from services.models.flow_correction import FlowCorrection


def test_a_residual_corrects_by_its_kernel_weight_and_only_its_primitive() -> None:
    correction = FlowCorrection(radius_px=5.0, radius_a=0.25, prior=0.3)
    correction.add("turn", np.array([80.0, 85.0]), np.array([0.0, 1.0]), np.array([-10.0, 0.0]))
    here = correction.of("turn", np.array([80.0, 85.0]), np.array([0.0, 1.0]))
    assert here == pytest.approx(np.array([[-10.0 / 1.3, 0.0]]))
    far = correction.of("turn", np.array([[80.0, 40.0], [80.0, 85.0]]), np.array([0.0, 1.0]))
    assert np.abs(far[0]).max() < 1e-6 and far[1] == pytest.approx(here[0])
    other = correction.of("turn", np.array([80.0, 85.0]), np.array([1.0, 0.0]))
    assert np.abs(other).max() < 1e-3  # other parameters: hardly a word
    assert not correction.of("side_step", np.array([80.0, 85.0]), np.array([0.0, 1.0])).any()
    correction.clear()
    assert not correction.of("turn", np.array([80.0, 85.0]), np.array([0.0, 1.0])).any()


def test_only_the_newest_residuals_are_kept() -> None:
    correction = FlowCorrection(size=2)
    for error in (100.0, 1.0, 1.0):
        correction.add("turn", np.zeros(2), np.zeros(2), np.array([error, 0.0]))
    assert correction.of("turn", np.zeros(2), np.zeros(2))[0, 0] == pytest.approx(2.0 / 2.3)
