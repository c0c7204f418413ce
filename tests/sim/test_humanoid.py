"""The humanoid bodies in pybullet: walking primitives, kick with CoP feedback, trap, falls."""

from __future__ import annotations

import math
import random

import numpy as np
import pybullet as pb
import pytest

from sim import spec as spec_mod
from sim.conformance import Bench, check_spec, humanoid_specs

HUMANOIDS = [s.name for s in humanoid_specs()]
BALL_SPEED_M_S = 0.5


@pytest.fixture(params=HUMANOIDS)
def spec(request: pytest.FixtureRequest) -> spec_mod.RobotSpec:
    return spec_mod.load(request.param)


def test_both_humanoids_ship() -> None:
    assert {"hoap1", "hoap2"} <= set(HUMANOIDS)


def test_conformance(spec: spec_mod.RobotSpec) -> None:
    assert check_spec(spec) == []


def _random_walk(spec: spec_mod.RobotSpec, seed: int, count: int) -> list[str]:
    bench = Bench(spec, seed=seed)
    rng = random.Random(seed)
    approach = [p for p in bench.firmware.primitives() if p.module == "approach"]
    falls = []
    try:
        for i in range(count):
            primitive = rng.choice(approach)
            params = {p.name: rng.uniform(p.min, p.max) for p in primitive.params}
            if bench.run(primitive.name, params).fell:
                falls.append(f"{i}: {primitive.name} {params}")
                bench.body.place(tuple(bench.planar_pose()[0]), 0.0)
    finally:
        bench.close()
    return falls


def test_random_primitives_do_not_fall(spec: spec_mod.RobotSpec) -> None:
    assert _random_walk(spec, seed=3, count=30) == []


@pytest.mark.slow
def test_200_random_primitives_do_not_fall(spec: spec_mod.RobotSpec) -> None:
    assert _random_walk(spec, seed=11, count=200) == []


def kick_spot_xy(bench: Bench, kicker: int) -> tuple[float, float]:
    """Where the firmware expects the ball for a kick with this foot, in the world."""
    gait = bench.firmware.gait  # type: ignore[attr-defined]
    spot, home = gait.kick_spot(kicker), gait.stance()[kicker]
    ankle, _ = bench.body.link_frame(bench.body.feet[kicker][1])
    return (float(ankle[0]) + spot[0] - home.x_m, float(ankle[1]) + spot[1] - home.y_m)


def middle_swing(bench: Bench) -> float:
    """The middle of the kick's swing range."""
    kick = next(p for p in bench.firmware.primitives() if p.name == "kick_left")
    swing = next(p for p in kick.params if p.name == "swing")
    return 0.5 * (swing.min + swing.max)


def _kick(spec: spec_mod.RobotSpec, cop_gain: float, hip_yaw_rad: float) -> tuple[float, float]:
    """Kick a ball with the left foot: (support-foot CoP RMS deviation, ball heading)."""
    bench = Bench(spec, ball=True)
    try:
        bench.firmware.cop_gain_rad_per_m_s = cop_gain  # type: ignore[attr-defined]
        ball_xy = kick_spot_xy(bench, 0)
        bench.world.place_ball(ball_xy, 0.0, 0.0)
        right = spec.feet[1]
        centre_y_m = float(np.mean([p[1] for p in right.sensors_xy_m]))
        cop_y_m = []
        bench.firmware.start("kick_left", {"hip_yaw": hip_yaw_rad, "swing": middle_swing(bench)})
        while not bench.firmware.tick(1.0 / 120.0):
            bench.step()
            forces, cops = bench.body.foot_sensors()
            if forces[0].sum() == 0.0 and forces[1].sum() > 0.0:
                cop_y_m.append(cops[1, 1])
        assert not bench.firmware.fallen()
        for _ in range(120):
            bench.step()
        ball = pb.getBasePositionAndOrientation(bench.world.ball_id, physicsClientId=bench.client)
        dx, dy = ball[0][0] - ball_xy[0], ball[0][1] - ball_xy[1]
        assert math.hypot(dx, dy) > 0.3, "the kick moves the ball"
        deviation_m = np.array(cop_y_m) - centre_y_m  # from y0_CoP, the firmware's reference
        return float(np.sqrt(np.mean(np.square(deviation_m)))), math.atan2(dy, dx)
    finally:
        bench.close()


def test_cop_feedback_steadies_the_support_foot(spec: spec_mod.RobotSpec) -> None:
    gain = spec.controller.params["cop_gain_rad_per_m_s"]
    with_feedback, _ = _kick(spec, gain, 0.0)
    without, _ = _kick(spec, 0.0, 0.0)
    assert with_feedback < without


def test_kick_direction_follows_the_hip_yaw(spec: spec_mod.RobotSpec) -> None:
    yaws = (-0.3, 0.0, 0.3)
    headings = [_kick(spec, spec.controller.params["cop_gain_rad_per_m_s"], y)[1] for y in yaws]
    assert headings == pytest.approx(yaws, abs=0.05), "the ball leaves along the hip yaw"


@pytest.mark.parametrize("side", ["left", "right"])
def test_trap_stops_a_rolling_ball(spec: spec_mod.RobotSpec, side: str) -> None:
    bench = Bench(spec, ball=True)
    try:
        trap = next(p for p in bench.firmware.primitives() if p.name == f"trap_{side}")
        reach = trap.params[0].max / 2
        gait = bench.firmware.gait  # type: ignore[attr-defined]
        lateral = (1.0 if side == "left" else -1.0) * (gait.stance_half_width_m + reach)
        bench.world.place_ball((0.5, lateral), BALL_SPEED_M_S, math.pi)
        bench.firmware.start(trap.name, {"reach": reach})
        positions = []
        while not bench.firmware.tick(1.0 / 120.0):
            bench.step()
            ball = pb.getBasePositionAndOrientation(
                bench.world.ball_id, physicsClientId=bench.client
            )
            positions.append(ball[0][:2])
        assert not bench.firmware.fallen()
        track = np.array(positions)
        assert track[:, 0].min() > 0.05, "the ball did not get past the foot"
        speed = np.linalg.norm(np.diff(track, axis=0), axis=1) * 120.0
        assert speed[: len(speed) * 3 // 4][-30:].max() < 0.02, "stopped while the trap holds"
    finally:
        bench.close()


def test_a_fall_is_detected_and_the_body_stands_again(spec: spec_mod.RobotSpec) -> None:
    bench = Bench(spec)
    try:
        pb.resetBasePositionAndOrientation(
            bench.body.id,
            [0, 0, 0.3],
            pb.getQuaternionFromEuler((1.2, 0, 0)),
            physicsClientId=bench.client,
        )
        assert bench.firmware.fallen()
        bench.body.place((0.0, 0.0), 0.0)  # the referee's reset
        pb.resetJointState(bench.body.id, bench.body.actuated[0], 0.4, physicsClientId=bench.client)
        outcome = bench.run("stand", {})
        assert not outcome.fell and outcome.max_tilt_rad < 0.05
        assert bench.run("forward_walk_left", {"stride": 1.0, "drift": 0.0}).forward_m > 0.02
    finally:
        bench.close()


def test_a_back_step_moves_the_body_back_and_aside(spec: spec_mod.RobotSpec) -> None:
    bench = Bench(spec)
    try:
        outcome = bench.run("back_step_left", {"back": 1.0, "drift": 0.5})
        assert not outcome.fell and outcome.forward_m < -0.02 and outcome.left_m > 0.005
    finally:
        bench.close()


def test_parameters_out_of_range_or_nan_are_refused(spec: spec_mod.RobotSpec) -> None:
    bench = Bench(spec)
    try:
        by_name = {p.name: p for p in bench.firmware.primitives()}
        walk = by_name["curve_walk_left"]
        assert "not finite" in (walk.refuse({"stride": math.nan, "turn": 0.5}) or "")
        assert "outside" in (walk.refuse({"stride": 0.5, "turn": 1.5}) or "")
        kick = by_name["kick_right"]
        assert kick.refuse({"hip_yaw": 0.2, "swing": kick.params[1].min}) is None
        assert "needs parameter swing" in (kick.refuse({"hip_yaw": 0.2}) or "")
        swing = kick.params[1].min
        assert "outside" in (kick.refuse({"hip_yaw": 0.5, "swing": swing}) or ""), "across: 0.4"
        assert kick.refuse({"hip_yaw": -0.5, "swing": swing}) is None, "away: 0.6"
        trap = by_name["trap_left"]
        assert "outside" in (trap.refuse({"reach": trap.params[0].max + 0.01}) or "")
        assert "no parameter" in (trap.refuse({"reach": 0.0, "speed": 1.0}) or "")
    finally:
        bench.close()


def test_the_two_bodies_differ() -> None:
    hoap1, hoap2 = spec_mod.load("hoap1"), spec_mod.load("hoap2")
    assert (len(hoap1.actuated_joints), len(hoap2.actuated_joints)) == (20, 23)
    assert hoap1.camera.fov_deg != hoap2.camera.fov_deg and hoap1.camera.lens != hoap2.camera.lens
    steps, heights = [], []
    for spec in (hoap1, hoap2):
        bench = Bench(spec)
        try:
            heights.append(bench.body.height_m)
            masses = [
                pb.getDynamicsInfo(bench.body.id, j, physicsClientId=bench.client)[0]
                for j in range(-1, pb.getNumJoints(bench.body.id, physicsClientId=bench.client))
            ]
            assert sum(masses) == pytest.approx(6.0 if spec is hoap1 else 7.0, abs=0.25)
            steps.append(bench.run("forward_walk_right", {"stride": 0.8, "drift": 0.0}).forward_m)
        finally:
            bench.close()
    assert 0.46 < heights[0] < 0.50 and 0.49 < heights[1] < 0.53
    assert steps[1] > steps[0] * 1.05, f"hoap2 steps further than hoap1 {steps}"
