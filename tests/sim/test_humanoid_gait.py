"""Pure parts of the humanoid firmware: leg IK and the phase/LIPM motion planner (no pybullet)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sim.firmware.humanoid.gait import BOTH, GRAVITY_M_S2, LEFT, RIGHT, Plan, plan_motion
from sim.firmware.humanoid.ik import LegGeometry, foot_rotation, leg_fk, leg_ik
from sim.firmware.humanoid.motions import (
    KICK_SOLE_HEIGHT_M,
    KICK_TOE_TO_BALL_M,
    Gait,
    fastest_kick_m_s,
    kick_phases,
    primitives,
    step_phases,
    trap_phases,
)

LEG = LegGeometry(thigh_m=0.1, shank_m=0.1)
GAIT = Gait.from_body(LEG, 0.039, com_height_m=0.25, foot_centre_x_m=0.01, foot_length_m=0.08)
DT_S = 1.0 / 120.0


@pytest.mark.parametrize(
    ("ankle", "yaw"),
    [((0.0, 0.0, -0.17), 0.0), ((0.04, 0.01, -0.15), 0.2), ((-0.03, -0.02, -0.16), -0.3)],
)
def test_leg_ik_reaches_the_target_with_a_flat_foot(
    ankle: tuple[float, float, float], yaw: float
) -> None:
    angles = leg_ik(LEG, ankle, yaw)
    np.testing.assert_allclose(leg_fk(LEG, angles), ankle, atol=1e-9)
    assert angles[0] == yaw
    assert angles[3] > 0.0, "the knee bends forward"
    assert angles[2] + angles[3] + angles[4] == pytest.approx(0.0), "sole parallel to the pelvis"
    assert angles[1] + angles[5] == pytest.approx(0.0)


def test_leg_ik_pitches_the_sole_about_its_own_axis() -> None:
    rng = np.random.default_rng(0)
    for _ in range(50):
        ankle = (rng.uniform(-0.05, 0.08), rng.uniform(-0.02, 0.07), -rng.uniform(0.12, 0.17))
        yaw, pitch = rng.uniform(-0.4, 0.4), rng.uniform(-0.5, 0.5)
        angles = leg_ik(LEG, ankle, yaw, pitch)
        np.testing.assert_allclose(leg_fk(LEG, angles), ankle, atol=1e-9)
        c, s = math.cos(yaw), math.sin(yaw)
        yawed = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
        pitched = np.array(
            [
                [math.cos(pitch), 0.0, math.sin(pitch)],
                [0, 1, 0],
                [-math.sin(pitch), 0, math.cos(pitch)],
            ]
        )
        np.testing.assert_allclose(foot_rotation(angles), yawed @ pitched, atol=1e-9)


def test_leg_ik_signs_follow_the_axes() -> None:
    forward = leg_ik(LEG, (0.05, 0.0, -0.16), 0.0)
    outward = leg_ik(LEG, (0.0, 0.03, -0.16), 0.0)
    assert forward[2] < leg_ik(LEG, (0.0, 0.0, -0.16), 0.0)[2], "foot forward: hip pitch −"
    assert outward[1] > 0.0, "foot to the left: hip roll +"


def test_leg_ik_out_of_reach_keeps_the_knee_bent() -> None:
    angles = leg_ik(LEG, (0.0, 0.0, -0.5), 0.0)
    assert angles[3] > 0.05
    assert np.linalg.norm(leg_fk(LEG, angles)) < LEG.length_m


def test_gait_timing_scales_with_the_pendulum() -> None:
    taller = Gait.from_body(LEG, 0.039, 0.36, foot_centre_x_m=0.0, foot_length_m=0.08)
    assert taller.step_s / GAIT.step_s == pytest.approx(math.sqrt(0.36 / 0.25))
    assert 0.25 < GAIT.step_s < 0.35


def _com_zmp(plan_com: np.ndarray) -> np.ndarray:
    accel = np.gradient(np.gradient(plan_com, DT_S, axis=0), DT_S, axis=0)
    return plan_com - accel * GAIT.com_height_m / GRAVITY_M_S2


def test_step_plan_starts_and_ends_at_rest_with_the_zmp_on_the_support_foot() -> None:
    stance = GAIT.stance()
    phases = step_phases(GAIT, LEFT, 0.04, 0.0, 0.0)
    plan = plan_motion((stance[LEFT], stance[RIGHT]), GAIT.mid(*stance), phases, DT_S, 0.25)
    com = plan.com_xy_m
    assert np.abs(com[1] - com[0]).max() < 1e-3 and np.abs(com[-1] - com[-2]).max() < 1e-3
    assert com[-1, 0] == pytest.approx(0.04 + GAIT.foot_centre_x_m, abs=1e-3)
    swing_left = plan.support == RIGHT
    zmp = _com_zmp(com)
    assert swing_left.any() and (plan.support == LEFT).any() and (plan.support == BOTH).any()
    # While the left foot swings, the pendulum's ZMP stays under the right foot (≤ 2 cm off).
    right_centre = GAIT.centre(stance[RIGHT])
    assert np.abs(zmp[swing_left, 1] - right_centre[1]).max() < 0.02
    assert plan.feet[LEFT, swing_left, 2].max() == pytest.approx(GAIT.lift_m, rel=0.05)
    half_width = GAIT.stance_half_width_m
    np.testing.assert_allclose(plan.feet[:, -1, :2], [[0.04, half_width], [0.04, -half_width]])


def test_turn_step_turns_the_pelvis_between_the_feet() -> None:
    stance = GAIT.stance()
    plan = plan_motion(
        (stance[LEFT], stance[RIGHT]),
        GAIT.mid(*stance),
        step_phases(GAIT, LEFT, 0.02, 0.0, 0.3),
        DT_S,
        0.25,
    )
    yaws = [plan.pelvis_yaw_rad(k) for k in range(plan.samples)]
    assert yaws[0] == 0.0 and yaws[-1] == pytest.approx(0.3)
    assert np.all(np.diff(yaws) >= -1e-12)


def _kick_plan(kicker: int, hip_yaw_rad: float, swing_m_s: float) -> Plan:
    stance = GAIT.stance()
    phases = kick_phases(GAIT, kicker, hip_yaw_rad, swing_m_s)
    return plan_motion((stance[LEFT], stance[RIGHT]), GAIT.mid(*stance), phases, DT_S, 0.25)


def _leg_angles(plan: Plan, foot: int) -> np.ndarray:
    """The leg's joint angles through a plan, as the firmware computes them (no CoM offset)."""
    side = 1.0 if foot == LEFT else -1.0
    angles = []
    for k in range(plan.samples):
        yaw = plan.pelvis_yaw_rad(k)
        c, s = math.cos(yaw), math.sin(yaw)
        x, y, z, foot_yaw, pitch = plan.feet[foot, k]
        hip_x = plan.com_xy_m[k, 0] - s * side * GAIT.hip_half_width_m
        hip_y = plan.com_xy_m[k, 1] + c * side * GAIT.hip_half_width_m
        dx, dy = x - hip_x, y - hip_y
        up = GAIT.hip_below_m - plan.pelvis_drop_m[k]
        ankle = (c * dx + s * dy, -s * dx + c * dy, z - up)
        angles.append(leg_ik(LEG, ankle, foot_yaw - yaw, pitch))
    return np.array(angles)


def _contact(kicker: int, hip_yaw_rad: float) -> np.ndarray:
    """Where the strike is designed to meet the ball: the ankle over the floor."""
    toe = GAIT.foot_centre_x_m + GAIT.foot_length_m / 2
    u = np.array([math.cos(hip_yaw_rad), math.sin(hip_yaw_rad)])
    return np.array(GAIT.kick_spot(kicker)) - (toe + KICK_TOE_TO_BALL_M) * u


def _strike_velocity(plan: Plan, kicker: int, hip_yaw_rad: float) -> np.ndarray:
    """The foot's velocity over the floor where the strike is designed to meet the ball."""
    foot = plan.feet[kicker, plan.phase_index == 3]
    k = int(np.argmin(np.linalg.norm(foot[:, :2] - _contact(kicker, hip_yaw_rad), axis=1)))
    return np.asarray((foot[k + 1, :2] - foot[k - 1, :2]) / (2 * DT_S))


@pytest.mark.parametrize(("kicker", "hip_yaw"), [(RIGHT, 0.3), (LEFT, 0.0), (LEFT, -0.2)])
def test_kick_strikes_through_the_ball_along_the_hip_yaw(kicker: int, hip_yaw: float) -> None:
    swing = 0.9 * fastest_kick_m_s(GAIT)
    plan = _kick_plan(kicker, hip_yaw, swing)
    velocity = _strike_velocity(plan, kicker, hip_yaw)
    assert np.linalg.norm(velocity) == pytest.approx(swing, rel=0.02), "meets the ball at swing"
    # The sole faces along the hip yaw (the ball leaves along the face's normal); the foot
    # moves that way too, off it by the hip roll's share of its vertical motion.
    assert math.atan2(velocity[1], velocity[0]) == pytest.approx(hip_yaw, abs=0.1)
    foot = plan.feet[kicker]
    near = np.linalg.norm(foot[:, :2] - _contact(kicker, hip_yaw), axis=1) < 0.02
    near &= plan.phase_index == 3
    assert np.abs(foot[near, 3] - hip_yaw).max() < 1e-9
    assert np.abs(foot[near, 2] - KICK_SOLE_HEIGHT_M).max() < 0.004
    assert (plan.support[foot[:, 2] > 1e-6] == RIGHT - kicker).all(), "kicks on the other foot"
    home = GAIT.stance()[kicker]
    np.testing.assert_allclose(foot[-1], [0.0, home.y_m, 0.0, 0.0, 0.0], atol=1e-9)


@pytest.mark.parametrize("hip_yaw", [-0.4, 0.0, 0.6])  # the left kick's range
def test_the_fastest_kick_swings_at_the_joint_speed_limit(hip_yaw: float) -> None:
    plan = _kick_plan(LEFT, hip_yaw, 10.0)
    rates = np.abs(np.diff(_leg_angles(plan, LEFT), axis=0)) / DT_S
    striking = plan.phase_index[1:] == 3
    limit = GAIT.joint_speed_rad_s
    assert rates[~striking].max() < 1.02 * limit
    assert rates[striking, 3].max() == pytest.approx(limit, rel=0.01), "the knee at its limit"
    # Holding the sole's heading while it pitches turns the hip yaw too, which asks the hip
    # pitch and ankle for up to a third more than the limit: the motors lag there briefly.
    assert rates[striking].max() < 1.35 * limit


def test_a_faster_swing_moves_the_foot_faster_on_the_same_path() -> None:
    plans = [_kick_plan(LEFT, 0.1, speed) for speed in (0.7, 0.9)]
    speeds = [np.linalg.norm(_strike_velocity(plan, LEFT, 0.1)) for plan in plans]
    assert speeds == pytest.approx([0.7, 0.9], rel=0.02)
    assert plans[0].samples > plans[1].samples
    for phase in (2, 3):  # the backswing and the stop after the ball
        ends = [plan.feet[LEFT, plan.phase_index == phase][-1] for plan in plans]
        np.testing.assert_allclose(ends[0][:4], ends[1][:4], atol=1e-9)


def test_trap_moves_the_foot_out_by_its_reach_and_back() -> None:
    stance = GAIT.stance()
    plan = plan_motion(
        (stance[LEFT], stance[RIGHT]), GAIT.mid(*stance), trap_phases(GAIT, LEFT, 0.04), DT_S, 0.25
    )
    assert plan.feet[LEFT, :, 1].max() == pytest.approx(stance[LEFT].y_m + 0.04)
    assert plan.pelvis_drop_m.max() > 0.0 and plan.pelvis_drop_m[-1] == 0.0
    assert plan.feet[LEFT, -1, 1] == pytest.approx(stance[LEFT].y_m)


def test_every_primitive_documents_its_parameters() -> None:
    table = primitives(GAIT)
    approach = [p for p in table.values() if p.spec.module == "approach"]
    assert len(approach) == 8
    for primitive in approach:
        assert len(primitive.spec.params) == 2
        assert all(p.meaning and p.unit for p in primitive.spec.params)
    assert {"kick_left", "kick_right", "trap_left", "trap_right", "stand", "idle"} <= set(table)
    kick = table["kick_left"].spec.params
    assert [p.name for p in kick] == ["hip_yaw", "swing"]
    assert kick[1].unit == "m/s" and kick[1].min < kick[1].max <= fastest_kick_m_s(GAIT)
