"""The mobile robot's 25 actions move it as named; a pushed ball rolls 1–3 m, straight."""

from __future__ import annotations

import math

import numpy as np
import pybullet as pb
import pytest

from schemas.commands import FixtureAck, SimFixture
from schemas.sensors import CameraImage
from sim.core import Outgoing, SimCore
from sim.firmware.wheels import action_names
from sim.world import load_world
from tests.sim.conftest import FakeClock, run_command

SIGN = {"qb": -2, "sb": -1, "st": 0, "sf": 1, "qf": 2}


def test_description_lists_the_25_actions_in_the_seeds_order(core: SimCore) -> None:
    description = core.description("mobile")
    names = [p.name for p in description.primitives]
    assert names[0] == "qb_qb" and names[23] == "qf_sf" and len(names) == 25
    assert description.body_kind == "mobile" and description.joint_count == 2
    assert description.camera.width_px == 160 and description.camera.height_px == 120


def _axle_xy(body) -> np.ndarray:  # type: ignore[no-untyped-def]
    """Midpoint between the wheels: the point a spin in place leaves where it is."""
    wheels = [body.link_frame(body.link_index[n])[0][:2] for n in ("left_wheel", "right_wheel")]
    return (wheels[0] + wheels[1]) / 2


def test_each_action_moves_the_robot_as_named(core: SimCore) -> None:
    body = core.robots["mobile"].body
    for seq, name in enumerate(action_names(), start=1):
        core.fixture(SimFixture(seq=seq, action="place_robot", target="mobile", x_m=-1.0))
        start_xy, start_yaw = _axle_xy(body), body.yaw_rad()
        run_command(core, "mobile", name, seq)
        heading = np.array([math.cos(start_yaw), math.sin(start_yaw)])
        forward_m = float((_axle_xy(body) - start_xy) @ heading)
        turn_rad = math.remainder(body.yaw_rad() - start_yaw, math.tau)
        left, right = (SIGN[level] for level in name.split("_"))
        if left + right == 0:
            assert abs(forward_m) < 0.01, (name, forward_m)
        else:
            assert np.sign(forward_m) == np.sign(left + right) and abs(forward_m) > 0.01, name
        if left == right:
            assert abs(turn_rad) < 0.03, (name, turn_rad)
        else:  # right wheel faster turns left (counter-clockwise, positive yaw)
            assert np.sign(turn_rad) == np.sign(right - left) and abs(turn_rad) > 0.05, name


def test_quick_is_faster_than_slow(core: SimCore) -> None:
    body = core.robots["mobile"].body
    travelled = {}
    for seq, name in enumerate(["sf_sf", "qf_qf"], start=1):
        core.fixture(SimFixture(seq=seq, action="place_robot", target="mobile", x_m=-1.0))
        run_command(core, "mobile", name, seq)
        travelled[name] = body.base_pose()[0][0] + 1.0
    assert travelled["qf_qf"] > 1.5 * travelled["sf_sf"] > 0


def test_the_first_frame_after_a_placement_says_so(core: SimCore) -> None:
    """Vision forgets what it saw at a frame flagged ``placed``: only the first frame after a
    placement (or the world's first) is."""

    def placed(out: Outgoing) -> list[bool]:
        return [m.placed for _, m in out if isinstance(m, CameraImage)]

    assert placed(run_command(core, "mobile", "sf_sf", 1)) == [True, False]
    assert placed(run_command(core, "mobile", "sf_sf", 2)) == [False, False]
    core.fixture(SimFixture(seq=3, action="place_robot", target="mobile", x_m=-1.0))
    assert placed(run_command(core, "mobile", "sf_sf", 4)) == [True, False]


def test_a_ball_pushed_at_1_m_s_rolls_1_to_3_m_straight_and_stops() -> None:
    world = load_world("pass").model_copy(update={"robots": ()})
    core = SimCore(world, seed=0, wall_clock_s=FakeClock())
    try:
        core.fixture(
            SimFixture(
                seq=1, action="roll_ball", x_m=-1.5, y_m=-0.8, speed_m_s=1.0, heading_rad=0.3
            )
        )
        ball = core.world.ball_id
        for _ in range(240 * 8):
            pb.stepSimulation(physicsClientId=core.client)
        (x, y, _), _ = pb.getBasePositionAndOrientation(ball, physicsClientId=core.client)
        speed = np.linalg.norm(pb.getBaseVelocity(ball, physicsClientId=core.client)[0])
    finally:
        core.close()
    travel = np.array([x + 1.5, y + 0.8])
    distance_m = float(np.linalg.norm(travel))
    assert 1.0 <= distance_m <= 3.0
    assert speed < 0.01
    off_line_m = abs(-math.sin(0.3) * travel[0] + math.cos(0.3) * travel[1])
    assert off_line_m < 0.02


@pytest.mark.parametrize("action", ["place_ball", "place_robot", "place_obstacle"])
def test_fixtures_off_the_field_or_unknown_are_refused(core: SimCore, action: str) -> None:
    out = core.fixture(SimFixture(seq=9, action=action, target="nobody", x_m=99.0))
    ack = out[-1][1]
    assert isinstance(ack, FixtureAck)
    assert ack.ok is False and ("off the field" in ack.reason or "no " in ack.reason)
