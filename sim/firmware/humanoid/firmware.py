"""The humanoid firmware: plays motion plans through leg IK with ankle balance feedback.

Two feedback loops keep a position-controlled biped up, both on the support ankle(s):
the torso's tilt and tilt rate (measured: without it the open-loop gait fell in 2–6 of 10 runs),
and during a kick the paper's CoP feedback, applied as a rate dθ4/dt = −K (y_CoP − y0_CoP)
because the direct form θ4 = −K e was unstable.
"""

from __future__ import annotations

import math

import numpy as np
import pybullet as pb

from schemas.commands import PrimitiveSpec
from sim.body import Body
from sim.firmware.humanoid.gait import BOTH, LEFT, RIGHT, Plan, plan_motion, smooth_step
from sim.firmware.humanoid.ik import LEG_JOINTS, LegGeometry, leg_ik
from sim.firmware.humanoid.motions import Gait, Primitive, hold_phases, primitives
from sim.spec import RobotSpec, SpecError

TILT_GAIN = 1.0
"""Ankle angle per radian of torso tilt."""
TILT_RATE_GAIN_S = 0.05
"""Ankle angle per rad/s of torso tilt rate."""
STANCE_TOLERANCE_RAD = 0.05
"""A primitive started further than this from the stance (after a reset, at power-on) first
blends the joints into it for STAND_BLEND_S and settles, so any primitive is safe to start."""
STAND_BLEND_S = 0.8


class Humanoid:
    """Firmware of a biped spec: walking steps, kick, trap, stand and idle (see ``motions``)."""

    def __init__(self, body: Body, spec: RobotSpec) -> None:
        self.body = body
        params = spec.controller.params
        try:
            legs = [list(params["left_leg"]), list(params["right_leg"])]
            self.cop_gain_rad_per_m_s = float(params["cop_gain_rad_per_m_s"])
        except KeyError as exc:
            raise SpecError(f"{spec.name}: [controller] needs {exc.args[0]}") from None
        joints = {j.name: j for j in spec.actuated_joints}
        order = [j.name for j in spec.actuated_joints]
        for leg in legs:
            if len(leg) != len(LEG_JOINTS) or not set(leg) <= set(joints):
                raise SpecError(f"{spec.name}: a leg lists {len(LEG_JOINTS)} actuated joints")
        self._leg_slots = [[order.index(name) for name in leg] for leg in legs]
        hip = joints[legs[LEFT][0]].xyz_m
        self.leg = LegGeometry(
            thigh_m=math.hypot(*joints[legs[LEFT][3]].xyz_m),
            shank_m=math.hypot(*joints[legs[LEFT][4]].xyz_m),
        )
        foot = spec.feet[LEFT]
        self.ankle_height_m = -foot.sole_z_m
        self._hip_half_width_m = abs(hip[1])
        com_in_root = com_in_root_m(body)
        self._com_from_hips_xy_m = np.array([com_in_root[0] - hip[0], com_in_root[1]])
        self.gait = Gait.from_body(
            self.leg,
            self._hip_half_width_m,
            com_height_m=float(
                self.ankle_height_m + 0.85 * self.leg.length_m + com_in_root[2] - hip[2]
            ),
            foot_centre_x_m=spec.link(foot.link).xyz_m[0],
            foot_length_m=float(np.ptp([p[0] for p in foot.sensors_xy_m])),
            com_from_hips_xy_m=(
                float(self._com_from_hips_xy_m[0]),
                float(self._com_from_hips_xy_m[1]),
            ),
            joint_speed_rad_s=min(
                joints[name].max_velocity_rad_s or math.inf for leg in legs for name in leg
            ),
        )
        self._table = primitives(self.gait)
        self._targets = np.zeros(len(order))
        self._running: Primitive | None = None
        self._params: dict[str, float] = {}
        self._plan: Plan | None = None
        self._tick = 0
        self._start_angles = np.zeros(len(order))
        self._tilt_prev = np.zeros(2)
        self._cop_centre_y_m = [float(np.mean([p[1] for p in f.sensors_xy_m])) for f in spec.feet]
        self._cop_roll_rad = np.zeros(2)
        self._blend_s = 0.0
        self._stance_rad = self.stance_angles_rad()
        body.initial_joint_angles_rad = self._stance_rad

    # --- the Firmware protocol ---------------------------------------------------------
    def primitives(self) -> list[PrimitiveSpec]:
        """Every primitive with its parameter ranges and meanings."""
        return [p.spec for p in self._table.values()]

    def start(self, primitive: str, params: dict[str, float]) -> None:
        """Begin a primitive; the plan is built on the first tick, when the period is known."""
        if primitive not in self._table:
            raise KeyError(f"unknown primitive {primitive!r}")
        self._running = self._table[primitive]
        self._params = dict(params)
        self._plan = None
        self._tick = 0
        self._start_angles = self.body.joint_state()[0]
        off_stance = np.abs(self._start_angles - self._stance_rad).max() > STANCE_TOLERANCE_RAD
        self._blend_s = STAND_BLEND_S if off_stance else 0.0
        self._tilt_prev = np.array(self.body.roll_pitch_rad())
        self._cop_roll_rad[:] = 0.0

    def tick(self, dt_s: float) -> bool:
        """Command one control period of the running primitive; True once it has finished."""
        if self._running is None:
            return True
        if self._plan is None or abs(self._plan.dt_s - dt_s) > 1e-12:
            self._plan = self._make_plan(self._running, dt_s)
        plan, k = self._plan, min(self._tick, self._plan.samples - 1)
        self._set_legs(plan, k)
        self._balance(plan, k, dt_s)
        elapsed_s = self._tick * dt_s
        if elapsed_s < self._blend_s:
            a = float(smooth_step(np.array(elapsed_s / self._blend_s)))
            self._targets = (1.0 - a) * self._start_angles + a * self._targets
        self.body.command_positions(self._targets)
        self._tick += 1
        if self._tick >= plan.samples:
            self._running = None
            return True
        return False

    def stop(self) -> None:
        """Abandon the primitive and hold the stance."""
        self._running = None
        self._blend_s = 0.0
        self._plan = None
        self.body.command_positions(self._stance_rad)

    def fallen(self) -> bool:
        """True when the torso tilts past the spec's limit."""
        return self.body.fallen()

    # --- helpers -----------------------------------------------------------------------
    def stance_angles_rad(self) -> np.ndarray:
        """Joint angles of the standing posture (arms, neck and waist at zero)."""
        plan = self._make_plan(self._table["idle"], 0.1, {"duration": 0.1})
        self._set_legs(plan, 0)
        return self._targets.copy()

    def _make_plan(
        self, primitive: Primitive, dt_s: float, params: dict[str, float] | None = None
    ) -> Plan:
        gait = self.gait
        phases = primitive.phases(self._params if params is None else params)
        if self._blend_s > 0.0:
            phases = hold_phases(gait, STAND_BLEND_S + 0.4) + phases
        start = gait.stance()
        return plan_motion(
            (start[LEFT], start[RIGHT]), gait.mid(*start), phases, dt_s, gait.com_height_m
        )

    def _set_legs(self, plan: Plan, k: int) -> None:
        """Leg joint targets from the plan's feet and pelvis at sample ``k``."""
        yaw = plan.pelvis_yaw_rad(k)
        c, s = math.cos(yaw), math.sin(yaw)
        cx, cy = self._com_from_hips_xy_m
        hips_x = plan.com_xy_m[k, 0] - (c * cx - s * cy)
        hips_y = plan.com_xy_m[k, 1] - (s * cx + c * cy)
        hip_z = self.ankle_height_m + self.gait.hip_below_m - plan.pelvis_drop_m[k]
        for foot, side in ((LEFT, 1.0), (RIGHT, -1.0)):
            x, y, z, foot_yaw, foot_pitch = plan.feet[foot, k]
            dx = x - (hips_x - s * side * self._hip_half_width_m)
            dy = y - (hips_y + c * side * self._hip_half_width_m)
            ankle = (c * dx + s * dy, -s * dx + c * dy, self.ankle_height_m + z - hip_z)
            self._targets[self._leg_slots[foot]] = leg_ik(
                self.leg, ankle, foot_yaw - yaw, foot_pitch
            )

    def _balance(self, plan: Plan, k: int, dt_s: float) -> None:
        """Tilt feedback on the supporting ankle(s); CoP feedback on a kick's support ankle."""
        tilt = np.array(self.body.roll_pitch_rad())
        rate = (tilt - self._tilt_prev) / dt_s
        self._tilt_prev = tilt
        roll, pitch = TILT_GAIN * tilt + TILT_RATE_GAIN_S * rate
        support = int(plan.support[k])
        feet = (LEFT, RIGHT) if support == BOTH else (support,)
        if self._running is not None and self._running.cop_feedback and support != BOTH:
            # y0_CoP is the middle of the sensors, where the plan puts the ZMP.
            error_m = self.body.foot_sensors()[1][support, 1] - self._cop_centre_y_m[support]
            self._cop_roll_rad[support] -= self.cop_gain_rad_per_m_s * error_m * dt_s
        for foot in feet:
            slots = self._leg_slots[foot]
            self._targets[slots[4]] += pitch
            self._targets[slots[5]] += roll + self._cop_roll_rad[foot]


def com_in_root_m(body: Body) -> np.ndarray:
    """The whole body's centre of mass in the root link's frame, at the current posture."""
    client, uid = body.client, body.id
    masses, points = [], []
    for link in [-1, *range(pb.getNumJoints(uid, physicsClientId=client))]:
        masses.append(pb.getDynamicsInfo(uid, link, physicsClientId=client)[0])
        if link == -1:
            points.append(pb.getBasePositionAndOrientation(uid, physicsClientId=client)[0])
        else:
            points.append(pb.getLinkState(uid, link, physicsClientId=client)[0])
    com = np.average(np.array(points), axis=0, weights=masses)
    origin, world_from_root = body.link_frame(-1)
    return world_from_root.T @ (com - origin)
