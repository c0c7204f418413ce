"""The humanoids' kick as a pass: the ball rolls to a partner 1–1.5 m away, further the faster
the swing, and the kicker stays up (pybullet, ground truth)."""

from __future__ import annotations

import math

import numpy as np
import pybullet as pb
import pytest

from sim import spec as spec_mod
from sim.conformance import Bench, humanoid_specs
from sim.core import CONTROL_DT_S
from tests.sim.test_humanoid import kick_spot_xy

HUMANOIDS = [s.name for s in humanoid_specs()]


def _kick(spec: spec_mod.RobotSpec, params: dict[str, float]) -> tuple[float, float, bool]:
    """Kick the ball from where the kick expects it: (travel until it stops, heading, fell)."""
    bench = Bench(spec, ball=True)
    try:
        assert bench.world.ball_id is not None
        start = np.array(kick_spot_xy(bench, 0))
        bench.world.place_ball((float(start[0]), float(start[1])), 0.0, 0.0)
        bench.firmware.start("kick_left", params)
        fell = False
        while not bench.firmware.tick(CONTROL_DT_S):
            bench.step()
            fell = fell or bench.firmware.fallen()
        for _ in range(60):  # stand a moment: a late fall counts
            bench.step()
            fell = fell or bench.firmware.fallen()
        pb.removeBody(bench.body.id, physicsClientId=bench.client)  # the ball rolls on alone
        for _ in range(int(20.0 / CONTROL_DT_S)):
            bench.step()
            velocity, _ = pb.getBaseVelocity(bench.world.ball_id, physicsClientId=bench.client)
            if math.hypot(*velocity[:2]) < 0.01:
                break
        position, _ = pb.getBasePositionAndOrientation(
            bench.world.ball_id, physicsClientId=bench.client
        )
        dx, dy = np.array(position[:2]) - start
        return math.hypot(dx, dy), math.atan2(dy, dx), fell
    finally:
        bench.close()


def _swing_range(spec: spec_mod.RobotSpec) -> tuple[float, float]:
    bench = Bench(spec)
    try:
        kick = next(p for p in bench.firmware.primitives() if p.name == "kick_left")
        swing = next(p for p in kick.params if p.name == "swing")
        return swing.min, swing.max
    finally:
        bench.close()


@pytest.mark.parametrize("robot", HUMANOIDS)
def test_a_middle_kick_rolls_the_ball_past_a_metre(robot: str) -> None:
    spec = spec_mod.load(robot)
    low, high = _swing_range(spec)
    travel, heading, fell = _kick(spec, {"hip_yaw": 0.1, "swing": 0.5 * (low + high)})
    assert not fell
    assert travel >= 1.0, f"{robot} rolled the ball {travel:.2f} m"
    assert heading == pytest.approx(0.1, abs=0.05)


@pytest.mark.parametrize("robot", HUMANOIDS)
def test_the_ball_rolls_further_the_faster_the_swing(robot: str) -> None:
    spec = spec_mod.load(robot)
    low, high = _swing_range(spec)
    travels = [_kick(spec, {"hip_yaw": 0.0, "swing": s})[0] for s in np.linspace(low, high, 3)]
    assert travels[0] < travels[1] < travels[2], f"{robot}: {np.round(travels, 2)}"
    # the slowest stops short of a partner 1 m away, the middle passes it, the fastest 1.6 m on
    assert 0.5 < travels[0] < 1.0 < travels[1] and travels[2] > 1.6, f"{robot}: {travels}"
