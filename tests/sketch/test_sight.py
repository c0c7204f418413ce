"""The experimenter's view test agrees with what the robot's camera renders."""

from __future__ import annotations

import math

import pytest

from orchestrator.sketch.sight import Sample, Sight, camera_mount_m
from schemas.referee import BodyPose
from sim import spec
from sim.core import SimCore
from sim.world import load_world
from tests.sim.conftest import FakeClock


def test_the_mobile_cameras_mount() -> None:
    # chassis → mast (0.11 ahead, 0.065 up), camera 0.015 ahead and 0.02 up on the mast.
    assert camera_mount_m(spec.load("mobile")) == pytest.approx((0.125, 0.085))


def _red_pixels(core: SimCore) -> int:
    rgb = core.robots["mobile"].body.camera_image().astype(int)
    red = (rgb[..., 0] > 90) & (rgb[..., 1] < 0.4 * rgb[..., 0]) & (rgb[..., 2] < 0.4 * rgb[..., 0])
    return int(red.sum())


def test_in_view_agrees_with_the_render_around_the_robot() -> None:
    world = load_world("sketch")
    sight = Sight.of(spec.load("mobile"), world)
    core = SimCore(world, seed=3, wall_clock_s=FakeClock())
    try:
        core.world.place_obstacle("box", (-2.25, -2.25), 0.0, 0.0)
        core.robots["mobile"].body.place((-1.0, 0.0), 0.0)
        agreed, views, slivers = 0, set(), 0
        for distance in (0.5, 1.0):
            for degrees in range(-90, 91, 10):
                bearing = math.radians(degrees)
                xy = (-1.0 + 0.125 + distance * math.cos(bearing), distance * math.sin(bearing))
                core.world.place_obstacle("shuttle", xy, 0.0, 0.3)
                poses = {p.name: p for p in core.referee.poses()}
                seen = sight.in_view(poses["mobile"], poses["shuttle"])
                red = _red_pixels(core)
                if 0 < red < 20:
                    slivers += 1  # a few pixels at the image's edge: either answer will do
                    continue
                assert seen == (red > 0), (distance, degrees, red)
                agreed += 1
                views.add(seen)
        assert views == {True, False}
        assert agreed >= 30 and slivers <= 8
    finally:
        core.close()


def _pose(name: str, x: float, y: float, yaw: float = 0.0) -> BodyPose:
    return BodyPose(name=name, x_m=x, y_m=y, z_m=0.055, yaw_rad=yaw)


def test_behind_the_camera_is_out_of_view() -> None:
    sight = Sight.of(spec.load("mobile"), load_world("sketch"))
    robot = _pose("mobile", 0.0, 0.0, yaw=math.pi / 2)  # facing +y
    assert sight.in_view(robot, _pose("shuttle", 0.0, 1.0))
    assert not sight.in_view(robot, _pose("shuttle", 0.0, -1.0))


def test_the_warning_is_the_time_in_view_without_a_break_up_to_contact() -> None:
    sight = Sight.of(spec.load("mobile"), load_world("sketch"))
    robot = _pose("mobile", 0.0, 0.0)  # facing +x

    def at(t: float, shuttle_seen: bool, box_seen: bool) -> Sample:
        ahead = {True: 1.0, False: -1.0}  # in front of the camera, or behind it
        poses = [
            robot,
            _pose("shuttle", ahead[shuttle_seen], 0.0),
            _pose("box", ahead[box_seen], 0.5),
        ]
        return t, {p.name: p for p in poses}

    samples = [at(1.0, True, True), at(2.0, False, True), at(3.0, True, True)]
    samples += [at(4.0, True, False), at(5.0, False, False)]
    assert sight.warning_s(samples, "mobile", "shuttle", 4.5) == 1.5  # since 3.0, not 1.0
    assert sight.warning_s(samples, "mobile", "shuttle", 2.5) == 0.0  # out of view when hit
    assert sight.warning_s(samples, "mobile", "box", 3.5) == 2.5
    assert sight.warning_s(samples, "mobile", "box", 4.5) == 0.0
