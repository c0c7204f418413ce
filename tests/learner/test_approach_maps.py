"""The approach maps: forward/inverse nets, the SOM's m_ij, serialisation."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
import torch
from torch import nn

from services.models.approach_maps import (
    ApproachMaps,
    Samples,
    label_som,
    train_maps,
    without_glitches,
)
from services.perception.cues import own_body_px, static_blobs_px
from tests.learner.approach_fakes import linear_samples

SIZE = (160.0, 120.0)
torch.set_num_threads(1)  # like the services: two cores shared by many processes


def test_inverse_of_forward_recovers_the_parameters_of_a_linear_map() -> None:
    matrices = {"walk": np.array([[8.0, -2.0], [1.0, 6.0]])}
    maps = train_maps(linear_samples(["walk"], matrices, 300), ["walk"], SIZE, np.zeros((0, 2)))
    rng = np.random.default_rng(1)
    a = rng.uniform(0.1, 0.9, (50, 2))
    r = rng.uniform((20.0, 20.0), (140.0, 100.0), (50, 2))
    flow = maps.predict_flow_px("walk", r, a)
    assert np.abs(flow - a @ matrices["walk"].T).max() < 1.0  # forward ≈ the true map (px)
    back = maps.params_for("walk", r, flow)
    assert np.abs(back - a).mean() < 0.05
    assert maps.metrics["forward_err_px/walk"] < 0.5
    assert maps.metrics["forward_err_px/walk"] < maps.metrics["forward_mean_err_px/walk"]


def test_som_nodes_carry_the_primitives_that_reach_them() -> None:
    rng = np.random.default_rng(0)
    centres = {0: (30.0, 30.0, 5.0, 0.0), 1: (130.0, 30.0, -5.0, 0.0), 2: (80.0, 100.0, 0.0, 8.0)}
    rows = []
    for k, centre in centres.items():
        rows += [(k, *(np.array(centre) + rng.normal(0.0, 0.5, 4))) for _ in range(60)]
    data = np.array(rows)
    names = np.array(["p0", "p1", "p2"])[data[:, 0].astype(int)]
    samples = Samples(
        names, np.full((len(data), 2), 0.5), data[:, 1:3], data[:, 3:5], np.ones(len(data), bool)
    )
    maps = train_maps(samples, ["p0", "p1", "p2"], SIZE, np.zeros((0, 2)), steps=10)
    for k, centre in centres.items():
        assert maps.candidates(np.array(centre[:2]), np.array(centre[2:])) == [f"p{k}"]
    for row in data:
        node = maps.node(row[1:3], row[3:5])
        assert maps.m[node].tolist() == (np.arange(3) == row[0]).tolist()


def test_label_som_sets_every_primitive_that_maps_to_a_node() -> None:
    codebook = np.zeros((2, 2, 2))
    codebook[0, 0], codebook[1, 1] = (0.0, 0.0), (1.0, 1.0)
    codebook[0, 1], codebook[1, 0] = (5.0, 5.0), (-5.0, -5.0)
    x = np.array([[0.1, 0.0], [0.0, 0.1], [0.9, 1.0]])
    m = label_som(codebook, x, np.array([1, 2, 2]), 3)
    assert m[0, 0].tolist() == [False, True, True]  # eq. 10: (0, 1, 1)
    assert m[1, 1].tolist() == [False, False, True]
    assert not m[0, 1].any() and not m[1, 0].any()


def test_maps_survive_serialisation() -> None:
    matrices = {"a": np.eye(2) * 5.0, "b": -np.eye(2) * 5.0}
    maps = train_maps(
        linear_samples(["a", "b"], matrices, 40),
        ["a", "b"],
        SIZE,
        np.array([[80.0, 100.0]]),
        steps=50,
    )
    loaded = ApproachMaps.from_bytes(maps.to_bytes())
    r, a = np.array([[50.0, 60.0]]), np.array([[0.3, 0.7]])
    assert np.allclose(loaded.predict_flow_px("b", r, a), maps.predict_flow_px("b", r, a))
    assert np.allclose(loaded.kick_targets_px, [[80.0, 100.0]])
    assert (loaded.m == maps.m).all() and loaded.dr_max_px == maps.dr_max_px
    assert np.allclose(loaded.ball_dr_px, maps.ball_dr_px) and len(loaded.ball_r_px) == 80


def test_dr_max_is_the_flow_a_step_gave_near_the_ball_along_the_way_it_must_go() -> None:
    """Far ahead (top) a turn sweeps the ball 10 px sideways, a stride brings it 1 px down;
    at the feet (bottom) a stride brings it 8 px down."""
    rng = np.random.default_rng(0)
    far = rng.uniform((40.0, 10.0), (120.0, 30.0), (40, 2))
    near = rng.uniform((40.0, 90.0), (120.0, 110.0), (40, 2))
    flows = np.vstack(
        [[[10.0, 0.0], [0.0, 1.0]] * 20, [[10.0, 0.0], [0.0, 8.0]] * 20]
    ) * rng.uniform(0.9, 1.0, (80, 1))
    samples = Samples(
        np.array(["a"] * 80),
        np.full((80, 2), 0.5),
        np.vstack([far, near]),
        flows,
        np.ones(80, bool),
    )
    maps = train_maps(samples, ["a"], SIZE, np.zeros((0, 2)), steps=10)
    down, side = np.array([0.0, 50.0]), np.array([-30.0, 0.0])
    assert 0.9 <= maps.dr_max_at(np.array([80.0, 20.0]), down) <= 1.0
    assert 7.2 <= maps.dr_max_at(np.array([80.0, 100.0]), down) <= 8.0
    assert 9.0 <= maps.dr_max_at(np.array([80.0, 20.0]), -side) <= 10.0
    assert maps.dr_max_at(np.array([80.0, 20.0]), side) == 0.5  # never went left: the floor
    few = Samples(
        samples.primitive[:20], samples.params[:20], far[:20], flows[:20], np.ones(20, bool)
    )
    few_maps = train_maps(few, ["a"], SIZE, np.zeros((0, 2)), steps=10)
    assert few_maps.dr_max_at(np.array([80.0, 20.0]), down) == few_maps.dr_max_px  # the image's


def test_n_step_counts_the_steps_through_the_local_dr_max_field() -> None:
    """A stride brings the ball 1 px closer above row 50 and 5 px below it: from row 30 to the
    target at row 100 that is 20 + 10 steps, not the 70 that row 30's Δr_max alone gives."""
    rows = np.arange(0.0, 120.0, 0.1)
    r = np.stack([np.full_like(rows, 80.0), rows], axis=1)
    flows = np.stack([np.zeros_like(rows), np.where(rows < 50.0, 1.0, 5.0)], axis=1)
    n = len(rows)
    samples = Samples(np.array(["a"] * n), np.full((n, 2), 0.5), r, flows, np.ones(n, bool))
    maps = train_maps(samples, ["a"], SIZE, np.zeros((0, 2)), steps=5)
    assert maps.steps_to(np.array([80.0, 30.0]), np.array([80.0, 100.0])) == pytest.approx(
        30.0, abs=1.0
    )
    assert maps.steps_to(np.array([80.0, 97.5]), np.array([80.0, 100.0])) == pytest.approx(0.5)


def test_a_blob_swap_is_left_out_of_training() -> None:
    samples = linear_samples(["walk"], {"walk": np.eye(2) * 5.0}, 300)
    samples.dr_px[:3] = [[0.0, 75.0], [0.0, -75.0], [60.0, -55.0]]  # partner ↔ own knee
    kept = without_glitches(samples)
    assert len(kept) == len(samples) - 3
    assert np.linalg.norm(kept.dr_px, axis=1).max() < 10.0


def test_blobs_that_never_move_are_the_robots_own_body() -> None:
    """Own knees stay put over every primitive; the partner ahead only over some."""
    rng = np.random.default_rng(0)
    own = [(70.0 + rng.normal(0, 0.3), 102.0) for _ in range(30)]
    partner = [(80.0 + rng.normal(0, 0.3), 20.0) for _ in range(30)]
    centres = np.array(own + partner)
    static = np.array([True] * 30 + [k % 2 == 0 for k in range(30)])
    cells = own_body_px(centres, static, primitives=30)
    assert len(cells) >= 1 and np.all(np.abs(cells - [70.0, 102.0]).max(axis=1) <= 3.0)
    assert len(own_body_px(centres[30:], np.ones(30, bool), primitives=300)) == 0  # seldom seen
    assert static_blobs_px([(10.0, 10.0), (50.0, 50.0)], [(10.5, 10.0), (58.0, 50.0)]) == [
        (10.5, 10.0)
    ]


def test_maps_keep_where_the_robot_sees_itself() -> None:
    maps = train_maps(
        linear_samples(["a"], {"a": np.eye(2)}, 20),
        ["a"],
        SIZE,
        np.zeros((0, 2)),
        steps=5,
        own_px=np.array([[70.0, 102.0]]),
    )
    assert np.allclose(ApproachMaps.from_bytes(maps.to_bytes()).own_px, [[70.0, 102.0]])


def test_som_neighbours_widen_the_candidates() -> None:
    maps = train_maps(
        linear_samples(["a"], {"a": np.eye(2)}, 20), ["a", "b"], SIZE, np.zeros((0, 2)), steps=5
    )
    maps.m[:] = False
    maps.m[7, 7, 0], maps.m[7, 8, 1] = True, True
    x = maps.som_codebook[7, 7]
    r = (x[:2] + 1.0) / 2.0 * np.array(SIZE)
    dr = x[2:] * maps.dr_scale_px
    assert maps.candidates(r, dr) == ["a"]
    assert maps.candidates(r, dr, radius=1) == ["a", "b"]


def test_maps_of_inconsistent_shapes_are_refused_on_load() -> None:
    maps = train_maps(
        linear_samples(["a"], {"a": np.eye(2)}, 20), ["a"], SIZE, np.zeros((0, 2)), steps=5
    )
    with pytest.raises(ValueError, match=r"m has shape \(15, 15, 1\) for .* and 2 primitives"):
        ApproachMaps.from_bytes(replace(maps, primitives=["a", "b"]).to_bytes())
    with pytest.raises(ValueError, match="forward net of unknown primitive 'c'"):
        ApproachMaps.from_bytes(replace(maps, forward={"c": maps.forward["a"]}).to_bytes())
    wide = nn.Sequential(nn.Linear(4, 3))
    with pytest.raises(ValueError, match="inverse net of a: Error"):
        ApproachMaps.from_bytes(replace(maps, inverse={"a": wide}).to_bytes())
    with pytest.raises(ValueError, match=r"own_px has shape \(3,\), not N×2"):
        ApproachMaps.from_bytes(replace(maps, own_px=np.zeros(3)).to_bytes())
