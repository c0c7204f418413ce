"""Coordination starts: the box is on the way, the shuttle crosses it, and a robot touching the
target is out of the shuttle's sweep."""

from __future__ import annotations

import math

import numpy as np

from orchestrator.sketch.phases import SHUTTLE_CLEAR_M, TARGET_XY_M, coordination_start


def _along_and_side(start_xy: tuple[float, float], point: tuple[float, ...]) -> tuple[float, float]:
    """``point`` in the frame of the straight line from the start to the target."""
    yaw = math.atan2(TARGET_XY_M[1] - start_xy[1], TARGET_XY_M[0] - start_xy[0])
    dx, dy = point[0] - start_xy[0], point[1] - start_xy[1]
    return dx * math.cos(yaw) + dy * math.sin(yaw), -dx * math.sin(yaw) + dy * math.cos(yaw)


def test_the_shuttle_crosses_well_before_the_target_and_clear_of_the_box() -> None:
    rng = np.random.default_rng(0)
    for _ in range(200):
        start = coordination_start(rng)
        distance = math.dist(start.robot_xy_m, TARGET_XY_M)
        assert distance >= 1.4
        box_along, box_side = _along_and_side(start.robot_xy_m, start.obstacles["box"])
        cross_along, cross_side = _along_and_side(start.robot_xy_m, start.obstacles["shuttle"])
        assert distance - cross_along >= SHUTTLE_CLEAR_M - 1e-9  # touching robot out of reach
        assert cross_along - box_along >= 0.35 - 1e-9  # the shuttle never sweeps the box
        assert abs(box_side) <= 0.1 + 1e-9 and box_along > 0.0  # the box is on the way
        assert abs(cross_side + 0.6) < 1e-9  # the shuttle starts at one end of its travel
