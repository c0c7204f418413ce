"""The target's percept from the tracker and its blob, and obstacle candidates from the flow."""

from __future__ import annotations

import numpy as np

from schemas.commands import CameraInfo
from schemas.cues import Blob
from services.models.motion_basis import FloorNoise
from services.perception.geometry import pinhole_focal_px
from services.perception.percepts import (
    Percept,
    candidate_cells,
    obstacle_percept,
    target_percept,
)
from tests.perception.percept_scenes import CONFIG, cues_of


def test_a_pinhole_target_looks_as_big_at_the_edge_as_at_the_centre() -> None:
    """A pinhole stretches an area by 1/cos³ of the bearing: the percept undoes it."""
    camera = CameraInfo(width_px=160, height_px=120, lens_id="pinhole-90", fov_deg=90, period_s=0.1)
    focal = pinhole_focal_px(camera)
    assert abs(focal - 80.0) < 1e-9
    centre = Blob(label="target", center_px=(80, 60), area_px=400.0, bbox_px=(70, 50, 20, 20))
    edge = Blob(label="target", center_px=(140, 60), area_px=400.0 / 0.8**3, bbox_px=(0, 0, 1, 1))
    at_centre = target_percept(cues_of(blobs=[centre]), 160, 120, CONFIG, focal_px=focal)
    at_edge = target_percept(cues_of(blobs=[edge]), 160, 120, CONFIG, focal_px=focal)
    raw_edge = target_percept(cues_of(blobs=[edge]), 160, 120, CONFIG)
    assert at_centre is not None and at_edge is not None and raw_edge is not None
    assert abs(at_edge.size_frac - at_centre.size_frac) < 1e-9
    assert raw_edge.size_frac > 1.3 * at_centre.size_frac


def test_a_region_moving_unlike_the_floor_is_the_obstacle() -> None:
    expected = np.tile([0.0, 3.0], (49, 1))  # driving forward: the floor flows down
    observed = expected + np.random.default_rng(2).normal(0.0, 0.3, expected.shape)
    region = [r * 7 + c for r in (3, 4) for c in (4, 5)]
    observed[region] = [4.0, 0.0]  # something crossing to the right
    observed[10] = np.nan  # one unmatched window alone is noise, not an obstacle
    percept = obstacle_percept(cues_of(observed), expected, 160, CONFIG)
    assert percept is not None
    assert percept.cells == frozenset(region)
    assert 0.55 < percept.x_frac < 0.85
    assert obstacle_percept(cues_of(expected.copy()), expected, 160, CONFIG) is None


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
    percept = obstacle_percept(cues_of(observed), expected, 160, CONFIG, noise=noise)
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
    seen = obstacle_percept(cues_of(observed), expected, 160, CONFIG)
    assert seen is not None and seen.unseen_for == 0
    turning = np.tile([11.3, 0.0], (49, 1))  # a turn moves everything 22.7 px (one column)
    followed = obstacle_percept(cues_of(turning), turning, 160, CONFIG, seen, frames=2.0)
    assert followed is not None and followed.unseen_for == 1
    assert followed.cells == frozenset(c + 1 for c in region)
    assert abs(followed.x_frac - seen.x_frac - 22.6 / 160) < 1e-6
    still = np.zeros((49, 2))
    held: Percept | None = followed
    for _ in range(CONFIG.obstacle_hold - 1):
        held = obstacle_percept(cues_of(still), still, 160, CONFIG, held)
        assert held is not None
    assert obstacle_percept(cues_of(still), still, 160, CONFIG, held) is None
    leaving = np.tile([60.0, 0.0], (49, 1))  # turned out of the image: gone at once
    assert obstacle_percept(cues_of(leaving), leaving, 160, CONFIG, seen, frames=2.0) is None


def test_the_target_blob_is_not_an_obstacle() -> None:
    expected = np.zeros((49, 2))
    observed = expected.copy()
    observed[[25, 26, 32, 33]] = np.nan  # a flat-coloured target cannot be matched
    blob = Blob(label="target", center_px=(110, 75), area_px=900.0, bbox_px=(85, 50, 50, 50))
    assert obstacle_percept(cues_of(observed, blobs=[blob]), expected, 160, CONFIG) is None
