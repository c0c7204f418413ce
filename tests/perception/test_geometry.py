"""The floor through the robot's camera: pixels to floor points and back, and an action's
motion from its flow."""

from __future__ import annotations

import math

import numpy as np
import pytest

from schemas.commands import CameraInfo
from services.perception.geometry import Floor, Rigid, rigid_fit

CAMERA = CameraInfo(
    width_px=160,
    height_px=120,
    lens_id="pinhole-90",
    fov_deg=90,
    period_s=0.15,
    pitch_rad=0.5,
    eye_height_m=0.142,
)

FLOOR = Floor.of(CAMERA)


def test_a_pixel_below_the_horizon_is_a_floor_point_and_projects_back() -> None:
    assert FLOOR is not None
    horizon = FLOOR.centre_px[1] - FLOOR.focal_px * math.tan(0.5)
    for u in (0.0, 40.0, 79.5, 159.0):
        for v in (horizon + 12.0, 60.0, 119.0):
            point = FLOOR.point((u, v))
            assert point is not None and point[0] > 0.0
            assert FLOOR.pixel(point) == pytest.approx((u, v), abs=1e-6)
    assert FLOOR.point((79.5, horizon - 1.0)) is None  # the sky has no floor
    # Straight below the image's centre, 0.142 m down at 0.5 rad: 0.142 / tan 0.5 ahead.
    centre = FLOOR.point(FLOOR.centre_px)
    assert centre == pytest.approx([0.142 / math.tan(0.5), 0.0], abs=1e-6)
    left = FLOOR.point((0.0, 119.0))
    assert left is not None and left[1] > 0.0  # the image's left is the robot's left


def test_no_floor_without_an_eye_height_or_for_a_fish_eye() -> None:
    assert Floor.of(CAMERA.model_copy(update={"eye_height_m": 0.0})) is None
    assert Floor.of(CAMERA.model_copy(update={"lens_id": "equidistant-160"})) is None


def test_rigid_maps_compose_invert_and_fit() -> None:
    turn = Rigid(0.3, (0.1, -0.05))
    points = np.random.default_rng(0).uniform(-1, 1, (20, 2))
    assert turn.then(turn.inverse()).apply(points) == pytest.approx(points)
    assert turn.scaled(2).angle_rad == pytest.approx(0.6)
    centre = turn.fixed_point()
    assert centre is not None and turn.apply(centre) == pytest.approx(centre)
    noisy = turn.apply(points) + np.random.default_rng(1).normal(0, 0.002, points.shape)
    fit = rigid_fit(points, noisy)
    assert fit.angle_rad == pytest.approx(0.3, abs=0.01)
    assert fit.shift_m == pytest.approx((0.1, -0.05), abs=0.01)


def test_an_actions_motion_comes_back_from_the_flow_it_makes() -> None:
    assert FLOOR is not None
    xs, ys = np.meshgrid(np.linspace(20, 140, 7), np.linspace(30, 110, 7))
    centers = np.stack([xs.ravel(), ys.ravel()], axis=1)
    # The robot drives 3 cm ahead and turns 0.05 rad left about a point 8 cm behind the lens.
    axle = np.array([-0.08, 0.0])
    turn = Rigid(0.05, (0.0, 0.0))
    robot = Rigid(0.05, tuple(axle - turn.apply(axle) + np.array([0.03, 0.0])))
    floor_moves = robot.inverse()
    flows = []
    for centre in centers:
        point = FLOOR.point(tuple(centre))
        after = None if point is None else FLOOR.pixel(floor_moves.apply(point))
        flows.append([np.nan, np.nan] if after is None else np.array(after) - centre)
    fitted = FLOOR.apparent_motion(centers, np.array(flows))
    assert fitted is not None
    assert fitted.inverse().angle_rad == pytest.approx(0.05, abs=1e-3)
    assert fitted.inverse().shift_m == pytest.approx(robot.shift_m, abs=2e-3)
