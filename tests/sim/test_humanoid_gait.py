"""Pure parts of the humanoid firmware: leg IK and the phase/LIPM motion planner (no pybullet)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sim.firmware.humanoid.gait import BOTH, GRAVITY_M_S2, LEFT, RIGHT, plan_motion
from sim.firmware.humanoid.ik import LegGeometry, leg_fk, leg_ik
from sim.firmware.humanoid.motions import Gait, kick_phases, primitives, step_phases, trap_phases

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


def test_kick_swings_the_foot_along_the_hip_yaw() -> None:
    stance = GAIT.stance()
    plan = plan_motion(
        (stance[LEFT], stance[RIGHT]), GAIT.mid(*stance), kick_phases(GAIT, RIGHT, 0.3), DT_S, 0.25
    )
    foot = plan.feet[RIGHT]
    k = int(np.argmax(foot[:, 0]))
    heading = math.atan2(foot[k, 1] - stance[RIGHT].y_m, foot[k, 0] - stance[RIGHT].x_m)
    assert heading == pytest.approx(0.3)
    assert (plan.support[foot[:, 2] > 1e-6] == LEFT).all(), "kicks only while on the other foot"
    np.testing.assert_allclose(foot[-1], [0.0, stance[RIGHT].y_m, 0.0, 0.0], atol=1e-9)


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
    assert len(approach) == 6
    for primitive in approach:
        assert len(primitive.spec.params) == 2
        assert all(p.meaning and p.unit for p in primitive.spec.params)
    assert {"kick_left", "kick_right", "trap_left", "trap_right", "stand", "idle"} <= set(table)
    assert table["kick_left"].spec.params[0].name == "hip_yaw"
