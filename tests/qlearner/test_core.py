"""Q-learning, state quantisation, obstacle candidates and §4.3's avoidance categories."""

from __future__ import annotations

import numpy as np
import pytest

from schemas.commands import CameraInfo
from schemas.cues import Blob, TrackedTarget, VisionCues
from services.models.motion_basis import FloorNoise
from services.qlearner.core import (
    LOST_LEFT,
    LOST_RIGHT,
    Percept,
    PerceptConfig,
    QTable,
    Quantiser,
    Shaping,
    action_categories,
    avoidance_action,
    candidate_cells,
    coarse_state,
    describe_visual_state,
    obstacle_percept,
    pinhole_focal_px,
    potential,
    target_percept,
)

CONFIG = PerceptConfig()
XS, YS = np.meshgrid(np.linspace(12, 148, 7), np.linspace(12, 108, 7))
CENTERS = np.stack([XS.ravel(), YS.ravel()], axis=1)


def _cues(
    flow: np.ndarray | None = None,
    targets: list[TrackedTarget] | None = None,
    blobs: list[Blob] | None = None,
) -> VisionCues:
    flow = np.zeros((49, 2)) if flow is None else flow
    return VisionCues(
        robot="mobile",
        frame_index=1,
        command_seq=1,
        last_of_command=True,
        blobs=blobs or [],
        flow_centers_px=CENTERS,
        flow_px=flow,
        compensated_flow_px=flow,
        targets=targets or [],
        latency_s=0.0,
    )


def test_q_learning_finds_the_shortest_way_along_a_chain() -> None:
    """States 0…5 of a chain, actions left/right, reward 1 on reaching state 5."""
    table = QTable(actions=2, gamma=0.9, alpha=0.5)
    rng = np.random.default_rng(0)
    for _ in range(300):
        s = int(rng.integers(5))
        while s != 5:
            a = table.choose(s, 0.3, rng)
            s_next = min(s + 1, 5) if a == 1 else max(s - 1, 0)
            table.learn(s, a, float(s_next == 5), s_next, s_next == 5)
            s = s_next
    assert [table.greedy(s, rng) for s in range(5)] == [1] * 5
    np.testing.assert_allclose(table.q[:5, 1], 0.9 ** np.arange(4, -1, -1), atol=1e-3)


def test_unvisited_states_back_off_to_the_same_view_with_other_last_actions() -> None:
    table = QTable(actions=3)
    table.update(table.state(7, 0), 2, 1.0, table.state(7, 0), True)
    assert table.greedy(table.state(7, 1), np.random.default_rng(0)) == 2
    replayed = QTable(actions=3)
    replayed.learn(0, 1, 0.0, 3, False)
    replayed.learn(3, 2, 1.0, 3, True)
    replayed.q[:] = 0.0
    replayed.replay(sweeps=1)  # one bootstrap step per sweep
    assert replayed.q[0, 1] == 0.0 and replayed.q[3, 2] == 1.0
    replayed.replay(sweeps=1)
    assert replayed.q[0, 1] == 0.9
    noisy = QTable(actions=2)
    for reward in (0.0, 1.0, 0.0, 1.0):  # replay weighs every sample, not the last ones
        noisy.learn(0, 0, reward, 0, True)
    noisy.replay(sweeps=3)
    assert noisy.q[0, 0] == 0.5


def test_the_coarse_table_answers_for_actions_the_full_state_has_not_tried() -> None:
    table = QTable(actions=3, min_visits=2)
    for visual in (9, 10, 11):  # left/medium, three different changes: action 1 always pays
        table.update(table.state(visual, 0), 1, 1.0, table.state(visual, 0), True)
    fresh = table.state(12, 2)  # left/medium too, with other changes and last action
    assert coarse_state(12) == 1 and table.coarse_visits[1, 1] == 3
    np.testing.assert_allclose(table.values(fresh), table.coarse_q[1])
    assert table.greedy(fresh, np.random.default_rng(0)) == 1
    assert coarse_state(LOST_RIGHT) == 10
    table.update(fresh, 0, 0.2, fresh, True)
    table.update(fresh, 0, 0.2, fresh, True)  # tried twice: its own value now
    assert table.values(fresh)[0] == table.q[fresh, 0]
    np.testing.assert_allclose(table.values(fresh, coarse_only=True), table.coarse_q[1])
    restored = QTable.from_bytes(table.to_bytes())
    np.testing.assert_array_equal(restored.coarse_q, table.coarse_q)
    np.testing.assert_array_equal(restored.values(fresh), table.values(fresh))


def test_progress_pays_for_a_nearer_more_central_sighting_and_losing_it_costs() -> None:
    shaping = Shaping()
    far, near = Percept(0.5, 0.09), Percept(0.5, 0.3)
    assert shaping.progress(far, near) > 0.0 > shaping.progress(near, far)
    assert shaping.progress(Percept(0.1, 0.09), far) > 0.0  # centring it
    assert shaping.progress(None, near) == shaping.progress(None, None) == 0.0
    assert shaping.progress(near, None) < 0.0
    assert potential(Percept(0.5, 12 / 49), shaping, area=True) > potential(
        Percept(0.5, 3 / 49), shaping, area=True
    )


def _seen(x: float, y: float, size: float) -> VisionCues:
    """The tracker on the target, and the target's smaller colour blob."""
    blob = Blob(label="target", center_px=(x, y), area_px=(0.6 * size) ** 2, bbox_px=(0, 0, 1, 1))
    tracked = TrackedTarget(label="target", lost=False, center_px=(x, y), size_px=size)
    return _cues(targets=[tracked], blobs=[blob])


def test_hand_made_tracker_outputs_map_to_the_documented_states() -> None:
    quantiser = Quantiser.for_target(CONFIG)
    percept = target_percept(_seen(20, 30, 8), 160, 120, CONFIG)
    assert describe_visual_state(quantiser.visual_state(percept)) == "left/small/move-none/none"
    state = quantiser.visual_state(target_percept(_seen(80, 40, 30), 160, 120, CONFIG))
    assert describe_visual_state(state) == "centre/medium/move-right/enlarge"
    assert quantiser.visual_state(target_percept(_cues(), 160, 120, CONFIG)) == LOST_RIGHT
    quantiser.visual_state(target_percept(_seen(30, 40, 30), 160, 120, CONFIG))
    assert quantiser.visual_state(None) == LOST_LEFT  # it left the view on the left
    blob = Blob(
        label="target", center_px=(80, 60), area_px=0.6 * 160 * 120, bbox_px=(0, 0, 160, 120)
    )
    close = target_percept(_cues(blobs=[blob]), 160, 120, CONFIG)
    assert close is not None and close.touching and close.size_frac > CONFIG.large_from


def test_a_pinhole_target_looks_as_big_at_the_edge_as_at_the_centre() -> None:
    """A pinhole stretches an area by 1/cos³ of the bearing: the percept undoes it."""
    camera = CameraInfo(width_px=160, height_px=120, lens_id="pinhole-90", fov_deg=90, period_s=0.1)
    focal = pinhole_focal_px(camera)
    assert abs(focal - 80.0) < 1e-9
    centre = Blob(label="target", center_px=(80, 60), area_px=400.0, bbox_px=(70, 50, 20, 20))
    edge = Blob(label="target", center_px=(140, 60), area_px=400.0 / 0.8**3, bbox_px=(0, 0, 1, 1))
    at_centre = target_percept(_cues(blobs=[centre]), 160, 120, CONFIG, focal_px=focal)
    at_edge = target_percept(_cues(blobs=[edge]), 160, 120, CONFIG, focal_px=focal)
    raw_edge = target_percept(_cues(blobs=[edge]), 160, 120, CONFIG)
    assert at_centre is not None and at_edge is not None and raw_edge is not None
    assert abs(at_edge.size_frac - at_centre.size_frac) < 1e-9
    assert raw_edge.size_frac > 1.3 * at_centre.size_frac


def test_a_tracker_report_without_the_colour_blob_is_no_sighting() -> None:
    """Out of view, the tracker's whole-image search can lock onto floor texture."""
    phantom = TrackedTarget(label="target", lost=False, center_px=(40, 90), size_px=12)
    quantiser = Quantiser.for_target(CONFIG)
    quantiser.visual_state(target_percept(_seen(30, 40, 30), 160, 120, CONFIG))
    assert target_percept(_cues(targets=[phantom]), 160, 120, CONFIG) is None
    assert quantiser.visual_state(None) == LOST_LEFT


def test_a_region_moving_unlike_the_floor_is_the_obstacle() -> None:
    expected = np.tile([0.0, 3.0], (49, 1))  # driving forward: the floor flows down
    observed = expected + np.random.default_rng(2).normal(0.0, 0.3, expected.shape)
    region = [r * 7 + c for r in (3, 4) for c in (4, 5)]
    observed[region] = [4.0, 0.0]  # something crossing to the right
    observed[10] = np.nan  # one unmatched window alone is noise, not an obstacle
    percept = obstacle_percept(_cues(observed), expected, 160, CONFIG)
    assert percept is not None
    assert percept.cells == frozenset(region)
    assert 0.55 < percept.x_frac < 0.85
    assert obstacle_percept(_cues(expected.copy()), expected, 160, CONFIG) is None


def test_windows_the_floor_made_noisy_in_stage_one_need_more_to_stand_out() -> None:
    """Where the empty floor's flow strayed or failed to match, the same is no obstacle."""
    expected = np.tile([0.0, 3.0], (49, 1))
    scale, unmatched = np.full(49, 0.2), np.zeros(49)
    top = list(range(7))
    scale[top], unmatched[top] = 1.5, 0.4  # the far floor near the horizon
    noise = FloorNoise(scale, unmatched)
    observed = expected.copy()
    observed[top[:4]] = np.nan
    observed[top[4:]] += [3.0, 0.0]  # 3 px off: under 3 σ there
    region = [r * 7 + c for r in (4, 5) for c in (2, 3)]
    observed[region] += [3.0, 0.0]  # the same 3 px where the floor flows true
    assert candidate_cells(observed, expected, CONFIG).sum() == 11  # without the noise model
    assert set(np.flatnonzero(candidate_cells(observed, expected, CONFIG, noise=noise))) == set(
        region
    )
    percept = obstacle_percept(_cues(observed), expected, 160, CONFIG, noise=noise)
    assert percept is not None and percept.cells == frozenset(region)


def test_an_unmatched_flat_window_stands_out_where_unmatched_floor_does_not() -> None:
    """The floor failed to match in the top rows in stage 1: there an unmatched window with
    texture is no obstacle, but a flat one (a box's face) is, as is one where the floor matched."""
    expected = np.tile([0.0, 3.0], (49, 1))
    unmatched = np.zeros(49)
    unmatched[:21] = 0.5
    noise = FloorNoise(np.full(49, 0.2), unmatched)
    observed = expected.copy()
    observed[:21] = np.nan
    texture = np.full(49, 12.0)
    face = [1, 2, 3, 8, 9, 10]
    texture[face] = 0.0
    cells = candidate_cells(observed, expected, CONFIG, noise=noise, texture=texture)
    assert set(np.flatnonzero(cells)) == set(face)
    observed[[30, 31, 37]] = np.nan  # where the floor always matched: texture or not
    cells = candidate_cells(observed, expected, CONFIG, noise=noise, texture=texture)
    assert set(np.flatnonzero(cells)) == {*face, 30, 31, 37}


def test_an_obstacle_that_stops_standing_out_is_followed_by_its_flow_then_dropped() -> None:
    """While the robot turns a static obstacle flows like the floor: it is followed by its
    windows' flow (two frame pairs an action) for ``obstacle_hold`` decisions, then forgotten."""
    expected = np.tile([0.0, 3.0], (49, 1))
    observed = expected.copy()
    region = [r * 7 + c for r in (3, 4) for c in (2, 3)]
    observed[region] = [0.0, 8.0]  # nearer than the floor: it flows faster
    seen = obstacle_percept(_cues(observed), expected, 160, CONFIG)
    assert seen is not None and seen.unseen_for == 0
    turning = np.tile([11.3, 0.0], (49, 1))  # a turn moves everything 22.7 px (one column)
    followed = obstacle_percept(_cues(turning), turning, 160, CONFIG, seen, frames=2.0)
    assert followed is not None and followed.unseen_for == 1
    assert followed.cells == frozenset(c + 1 for c in region)
    assert abs(followed.x_frac - seen.x_frac - 22.6 / 160) < 1e-6
    still, held = np.zeros((49, 2)), followed
    for _ in range(CONFIG.obstacle_hold - 1):
        held = obstacle_percept(_cues(still), still, 160, CONFIG, held)
        assert held is not None
    assert obstacle_percept(_cues(still), still, 160, CONFIG, held) is None
    leaving = np.tile([60.0, 0.0], (49, 1))  # turned out of the image: gone at once
    assert obstacle_percept(_cues(leaving), leaving, 160, CONFIG, seen, frames=2.0) is None


def test_the_target_blob_is_not_an_obstacle() -> None:
    expected = np.zeros((49, 2))
    observed = expected.copy()
    observed[[25, 26, 32, 33]] = np.nan  # a flat-coloured target cannot be matched
    blob = Blob(label="target", center_px=(110, 75), area_px=900.0, bbox_px=(85, 50, 50, 50))
    assert obstacle_percept(_cues(observed, blobs=[blob]), expected, 160, CONFIG) is None


def test_avoidance_leaves_the_tracking_category() -> None:
    coefficients = np.array([[x, y] for x in (-2, -1, 1, 2) for y in (-2, -1, 1, 2)], float) * 5
    coefficients[:8, 0] -= 20  # two well separated halves in a1 …
    coefficients[::2, 1] += 30  # … and in a2: four clear groups
    categories = action_categories(coefficients)
    assert len(set(categories)) == 4
    values = np.linspace(0.0, 1.0, 16)
    rng = np.random.default_rng(0)
    chosen = avoidance_action(values, categories, rng)
    assert categories[chosen] != categories[15]
    others = np.flatnonzero(categories != categories[15])
    assert values[chosen] == values[others].min()


def test_values_from_a_sample_or_two_neither_win_the_policy_nor_the_bootstrap() -> None:
    """Coarse state 1 (left/medium): action 0 tried once and lucky, action 1 tried often."""
    table = QTable(actions=3, min_visits=5)
    here, there = table.state(0, 0), table.state(9, 0)  # left/small leads to left/medium
    table.learn(there, 0, 0.9, there, True)
    for _ in range(6):
        table.learn(there, 1, 0.5, there, True)
        table.learn(here, 2, 0.0, there, False)
    table.replay(sweeps=3)
    assert table.coarse_q[1, 0] > table.coarse_q[1, 1]
    assert table.greedy(there, np.random.default_rng(0), coarse_only=True) == 1
    np.testing.assert_allclose(table.coarse_q[0, 2], 0.9 * 0.5)  # not 0.9 × 0.9
    np.testing.assert_allclose(table.q[here, 2], 0.9 * 0.9)  # the full state tried both


def test_a_q_table_of_another_shape_is_refused_on_load() -> None:
    payload = QTable(actions=9).to_bytes()
    assert QTable.from_bytes(payload, actions=9).q.shape == (83 * 9, 9)
    with pytest.raises(ValueError, match="Q-table has 9 actions, expected 25"):
        QTable.from_bytes(payload, actions=25)
    table = QTable(actions=9)
    table.coarse_visits = np.zeros((11, 8), dtype=np.int64)
    with pytest.raises(ValueError, match=r"coarse_visits has shape \(11, 8\), not \(11, 9\)"):
        QTable.from_bytes(table.to_bytes())
