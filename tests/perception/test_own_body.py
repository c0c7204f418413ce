"""The robot's own legs are never the partner: its knee cells and anything at its feet's row."""

from __future__ import annotations

import numpy as np

from services.perception.cues import FEET_MARGIN_PX, OwnBody, receiver_px
from tests.learner.approach_fakes import blob, frame
from tests.selector.test_core import MATRICES, fake_maps


def test_a_knee_blob_at_the_feet_row_is_the_robots_own_leg() -> None:
    own = OwnBody(np.zeros((0, 2)), feet_row_px=82.0)
    legs = frame(1, [blob("knee", (57.0, 85.0))])
    assert receiver_px(legs, ["knee"], 120.0, own) is None
    assert receiver_px(legs, ["knee"], 120.0) is not None  # nothing known of itself: taken
    partner = frame(2, [blob("knee", (57.0, 85.0)), blob("knee", (90.0, 40.0))])
    assert np.allclose(receiver_px(partner, ["knee"], 120.0, own), [90.0, 40.0])  # type: ignore[arg-type]


def test_the_knee_cells_are_left_out_too() -> None:
    own = OwnBody(np.array([[70.0, 60.0]]))
    assert receiver_px(frame(1, [blob("knee", (70.5, 60.5))]), ["knee"], 120.0, own) is None


def test_the_maps_feet_row_lies_just_above_the_highest_kicking_position() -> None:
    maps = fake_maps(MATRICES)
    maps.kick_targets_px = np.array([[74.0, 85.3], [87.0, 86.0]])
    assert maps.own_body.feet_row_px == 85.3 - FEET_MARGIN_PX
    maps.kick_targets_px = np.zeros((0, 2))
    assert maps.own_body.feet_row_px == np.inf
