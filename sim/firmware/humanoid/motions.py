"""The humanoid's primitives as phase lists: walking steps, kick, trap, stand and idle.

Everything a motion needs is derived from the body's geometry (``Gait.from_body``): the step
period from the CoM height (an inverted pendulum's time constant), lengths from the leg length.
Walking parameters are fractions of the body's own largest stable step, so every body can use
its whole range and two bodies given the same parameters take different steps, as two robots
with their own motor parameters would. A kick's swing is a foot speed (m/s), the same kick on
every body, up to what each body's joints allow.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from schemas.commands import ParamSpec, PrimitiveSpec
from sim.firmware.humanoid.gait import GRAVITY_M_S2, LEFT, RIGHT, FootPose, Phase
from sim.firmware.humanoid.ik import LegGeometry, leg_fk, leg_ik

STEP_PERIOD_PER_TIME_CONSTANT = 1.8
"""Half-step period over sqrt(z_CoM / g): 0.30 s for a 0.27 m CoM (a walking biped, measured)."""


@dataclass(frozen=True)
class Gait:
    """Timing and lengths of every motion of one body."""

    leg: LegGeometry
    com_height_m: float
    step_s: float
    double_support_fraction: float
    lift_m: float
    stance_half_width_m: float
    hip_below_m: float
    """Walking height: vertical hip-to-ankle distance."""
    foot_centre_x_m: float
    foot_length_m: float
    max_stride_m: float
    max_side_m: float
    max_turn_rad: float
    kick_lift_m: float
    max_trap_reach_m: float
    trap_hold_s: float
    hip_half_width_m: float = 0.0
    com_from_hips_xy_m: tuple[float, float] = (0.0, 0.0)
    """The centre of mass relative to the middle of the hips, in the pelvis frame."""
    joint_speed_rad_s: float = 5.0
    """The leg joints' speed limit (the slowest joint's)."""

    @classmethod
    def from_body(
        cls,
        leg: LegGeometry,
        hip_half_width_m: float,
        com_height_m: float,
        foot_centre_x_m: float,
        foot_length_m: float,
        com_from_hips_xy_m: tuple[float, float] = (0.0, 0.0),
        joint_speed_rad_s: float = 5.0,
    ) -> Gait:
        """A gait scaled to the body: lengths by leg length, times by the pendulum constant."""
        length = leg.length_m
        return cls(
            leg=leg,
            hip_half_width_m=hip_half_width_m,
            com_from_hips_xy_m=com_from_hips_xy_m,
            joint_speed_rad_s=joint_speed_rad_s,
            com_height_m=com_height_m,
            step_s=STEP_PERIOD_PER_TIME_CONSTANT * math.sqrt(com_height_m / GRAVITY_M_S2),
            double_support_fraction=0.25,
            lift_m=0.15 * length,
            stance_half_width_m=1.15 * hip_half_width_m,
            hip_below_m=0.85 * length,
            foot_centre_x_m=foot_centre_x_m,
            foot_length_m=foot_length_m,
            # One primitive is one step-to step (each foot moves once, by the stride), so a
            # swing covers one stride, not the two of a continuous gait: 0.4 leg lengths
            # (0.072 m for hoap1) walked 40 random primitives of both bodies without a fall.
            max_stride_m=0.4 * length,
            max_side_m=0.15 * length,
            max_turn_rad=0.3,
            kick_lift_m=0.2 * length,
            max_trap_reach_m=0.25 * length,
            trap_hold_s=1.2,
        )

    def stance(self, x_m: float = 0.0, y_m: float = 0.0, yaw_rad: float = 0.0) -> list[FootPose]:
        """Both feet side by side under a pelvis at (x, y, yaw), left first."""
        c, s = math.cos(yaw_rad), math.sin(yaw_rad)
        w = self.stance_half_width_m
        return [FootPose(x_m - s * side * w, y_m + c * side * w, yaw_rad) for side in (1.0, -1.0)]

    def centre(self, foot: FootPose) -> tuple[float, float]:
        """Middle of a foot's sole, where a single-support ZMP should stay."""
        d = self.foot_centre_x_m
        return (foot.x_m + d * math.cos(foot.yaw_rad), foot.y_m + d * math.sin(foot.yaw_rad))

    def mid(self, a: FootPose, b: FootPose) -> tuple[float, float]:
        """Middle between two feet's sole centres (the double-support ZMP at rest)."""
        (ax, ay), (bx, by) = self.centre(a), self.centre(b)
        return (0.5 * (ax + bx), 0.5 * (ay + by))

    def kick_spot(self, kicker: int) -> tuple[float, float]:
        """Where a kick with this foot expects the ball's centre, in the plan frame."""
        home = self.stance()[kicker]
        toe = self.foot_centre_x_m + self.foot_length_m / 2
        return (home.x_m + toe + KICK_SPOT_AHEAD_OF_TOE_M, home.y_m)

    @property
    def kick_hip_m(self) -> float:
        """Hip height over the ankles' floor level while kicking (risen by ``KICK_RAISE``)."""
        return self.hip_below_m + KICK_RAISE * self.leg.length_m

    @property
    def swing_s(self) -> float:
        """Single-support time of one step."""
        return (1.0 - self.double_support_fraction) * self.step_s

    @property
    def shift_s(self) -> float:
        """Time to move the weight from standing onto one foot (or back), at rest at both ends."""
        return self.step_s


def step_phases(gait: Gait, lead: int, dx_m: float, dy_m: float, dyaw_rad: float) -> list[Phase]:
    """One step: the lead foot, then the other beside it; the pelvis moves (dx, dy, dyaw)."""
    trail = RIGHT - lead
    start = gait.stance()
    end = gait.stance(dx_m, dy_m, dyaw_rad)
    return [
        Phase(gait.shift_s, gait.centre(start[trail])),
        Phase(gait.swing_s, gait.centre(start[trail]), lead, end[lead], gait.lift_m),
        Phase(gait.double_support_fraction * gait.step_s, gait.centre(end[lead])),
        Phase(gait.swing_s, gait.centre(end[lead]), trail, end[trail], gait.lift_m),
        Phase(gait.shift_s, gait.mid(*end)),
    ]


KICK_SPOT_AHEAD_OF_TOE_M = 0.09
"""Where a kick expects the ball's centre: this far ahead of the front foot sensors in the
stance, on the kicking foot's line (the approach's kicking position, 0.13 m ahead of the root:
a 0.04 m ball about 4 cm clear of the toe)."""
KICK_TOE_TO_BALL_M = 0.05
"""At the middle of the strike the front sensors are this far behind the expected ball centre,
where the toe (a centimetre ahead of them) meets a 0.04 m ball."""
KICK_SOLE_HEIGHT_M = 0.028
"""Sole height through the strike: the foot's front face then spans the ball's centre height."""
KICK_WINDOW_RAD = (0.12, 0.2)
"""Hip and knee travel at full speed before and after the middle of the strike: the ball is
met at that speed anywhere ±2 cm from where it is expected, and pushed on for a while."""
KICK_RAMP_RAD = (0.25, 0.2)
"""Hip and knee travel to reach full speed from the backswing and to stop after the ball."""
KICK_RAISE = 0.04
"""How far the pelvis rises for a kick, in leg lengths: the straighter legs swing the foot
faster and need less hip roll (measured on hoap1's fastest kicks: 1.80–2.19 m, not 1.71–2.09)."""
KICK_SLOWEST_M_S = 0.6
"""The slowest kick's foot speed through the ball, the same for every body: the ball leaves at
about the foot's speed, and on the field's 0.25 m/s² rolling resistance it rolls 0.6–0.85 m,
short of a partner 1 m away, so every pace up to one is on offer (no fall in 96 kicks at
0.6–1.24 m/s, ``benchmarks/kick_physics.py --levels 4 --trials 3 --brief``)."""


@dataclass(frozen=True)
class Strike:
    """A kick's swing as a straight line in joint space through the contact posture.

    Hip pitch and knee turn together (the hip flexes as the knee straightens), which moves the
    ankle forward along the hip yaw at a nearly constant speed and height around the contact,
    the fastest way the joint speed limits allow. The ankle pitch turns at most at its own
    limit, so a fast swing meets the ball with the sole level, toe down before, toe up after.
    """

    gait: Gait
    hip_xy_m: np.ndarray
    """The kicking hip over the floor (plan frame) while the body stands on the other foot."""
    pelvis_yaw_rad: float
    yaw_rad: float
    at_contact_rad: np.ndarray
    """Leg joints at the middle of the strike."""
    per_rad: np.ndarray
    """Leg joint change per radian of hip travel."""
    speed_rad_s: float
    """Hip and knee speed through the window."""
    metres_per_rad: float
    """Foot travel per radian of hip travel at the contact."""

    @property
    def foot_m_s(self) -> float:
        """The foot's speed at the contact."""
        return self.speed_rad_s * self.metres_per_rad

    @classmethod
    def design(cls, gait: Gait, kicker: int, hip_yaw_rad: float, foot_m_s: float) -> Strike:
        """The strike of a kick along ``hip_yaw_rad`` with the foot meeting the ball at
        ``foot_m_s`` (at most what the joint speed limits allow)."""
        side = 1.0 if kicker == LEFT else -1.0
        support = gait.centre(gait.stance()[RIGHT - kicker])
        pelvis_yaw = 0.5 * hip_yaw_rad  # halfway between the feet, as the plan turns it
        c, s = math.cos(pelvis_yaw), math.sin(pelvis_yaw)
        cx, cy = gait.com_from_hips_xy_m
        w = side * gait.hip_half_width_m
        hip = np.array(support) - np.array([c * cx - s * cy, s * cx + c * cy])
        hip += np.array([-s * w, c * w])
        toe = gait.foot_centre_x_m + gait.foot_length_m / 2
        u = np.array([math.cos(hip_yaw_rad), math.sin(hip_yaw_rad)])
        contact = np.array(gait.kick_spot(kicker)) - (toe + KICK_TOE_TO_BALL_M) * u
        dx, dy = contact - hip
        ankle = (c * dx + s * dy, -s * dx + c * dy, KICK_SOLE_HEIGHT_M - gait.kick_hip_m)
        at_contact = np.array(leg_ik(gait.leg, ankle, hip_yaw_rad - pelvis_yaw))
        fastest = gait.joint_speed_rad_s
        sweep = np.array([0.0, 0.0, -1.0, -1.0, 0.0, 0.0])
        metres_per_rad = float(
            np.linalg.norm(
                leg_fk(gait.leg, at_contact + 1e-4 * sweep) - leg_fk(gait.leg, at_contact)
            )
            / 1e-4
        )
        speed = min(fastest, foot_m_s / metres_per_rad)
        sweep[4] = min(2.0, fastest / speed)  # the ankle keeps the sole level if it can
        return cls(gait, hip, pelvis_yaw, hip_yaw_rad, at_contact, sweep, speed, metres_per_rad)

    def rows(self, travel_rad: np.ndarray) -> np.ndarray:
        """Foot rows (x, y, z, yaw, pitch) at these hip travels from the contact posture."""
        out = np.empty((len(travel_rad), 5))
        c, s = math.cos(self.pelvis_yaw_rad), math.sin(self.pelvis_yaw_rad)
        for i, travel in enumerate(travel_rad):
            angles = self.at_contact_rad + travel * self.per_rad
            x, y, z = leg_fk(self.gait.leg, angles)
            out[i, :3] = (
                self.hip_xy_m[0] + c * x - s * y,
                self.hip_xy_m[1] + s * x + c * y,
                z + self.gait.kick_hip_m,
            )
            out[i, 4] = float(angles[2] + angles[3] + angles[4])
        out[:, 3] = self.yaw_rad
        return out

    def pose(self, travel_rad: float) -> FootPose:
        """The foot at one hip travel from the contact posture."""
        x, y, z, yaw, pitch = self.rows(np.array([travel_rad]))[0]
        return FootPose(float(x), float(y), float(yaw), float(z), float(pitch))

    @property
    def start_rad(self) -> float:
        """Hip travel of the backswing, where the strike starts from rest."""
        return -KICK_WINDOW_RAD[0] - KICK_RAMP_RAD[0]

    @property
    def duration_s(self) -> float:
        """From the backswing to the stop after the ball."""
        return (2.0 * sum(KICK_RAMP_RAD) + sum(KICK_WINDOW_RAD)) / self.speed_rad_s

    def travel_rad(self, t_s: np.ndarray) -> np.ndarray:
        """Hip travel at these times since the backswing: speed up, constant speed, slow down.

        The speed rises and falls as 3u² − 2u³, so the acceleration is continuous.
        """
        w = self.speed_rad_s
        t_in, t_out = 2.0 * KICK_RAMP_RAD[0] / w, 2.0 * KICK_RAMP_RAD[1] / w
        t_slow = t_in + sum(KICK_WINDOW_RAD) / w
        u = np.clip(t_s / t_in, 0.0, 1.0)
        v = np.clip((t_s - t_slow) / t_out, 0.0, 1.0)
        cruise = np.clip(t_s - t_in, 0.0, t_slow - t_in)
        ramp_in = w * t_in * (u**3 - u**4 / 2)
        ramp_out = w * t_out * (v - v**3 + v**4 / 2)
        return self.start_rad + ramp_in + w * cruise + ramp_out

    def path(self, t_s: np.ndarray) -> np.ndarray:
        """Foot rows at these times since the backswing (a ``Phase.path``)."""
        return self.rows(self.travel_rad(t_s))


def fastest_kick_m_s(gait: Gait) -> float:
    """The foot speed of this body's fastest straight kick (joints at the planned limit)."""
    return Strike.design(gait, LEFT, 0.0, math.inf).foot_m_s


def kick_phases(gait: Gait, kicker: int, hip_yaw_rad: float, swing_m_s: float) -> list[Phase]:
    """Stand on one foot, lift the other to a backswing, strike along ``hip_yaw_rad`` through
    where the ball is expected with the foot at ``swing_m_s``, then put the foot back."""
    support = RIGHT - kicker
    stance = gait.stance()
    home = stance[kicker]
    on_support = gait.centre(stance[support])
    strike = Strike.design(gait, kicker, hip_yaw_rad, swing_m_s)
    lift = gait.kick_lift_m
    up = gait.hip_below_m - gait.kick_hip_m  # negative: a rise
    backswing = strike.pose(strike.start_rad)
    return [
        Phase(gait.shift_s, on_support, pelvis_drop_m=up),
        Phase(0.4, on_support, kicker, backswing, 0.25 * lift, pelvis_drop_m=up),
        Phase(0.15, on_support, kicker, backswing, pelvis_drop_m=up),
        Phase(strike.duration_s + 0.05, on_support, kicker, pelvis_drop_m=up, path=strike.path),
        Phase(0.6, on_support, kicker, FootPose(home.x_m, home.y_m, 0.0, lift), pelvis_drop_m=up),
        Phase(0.3, on_support, kicker, home, pelvis_drop_m=up),
        Phase(gait.shift_s, gait.mid(*stance)),
    ]


def trap_phases(gait: Gait, trapper: int, reach_m: float) -> list[Phase]:
    """Put one foot out sideways by ``reach_m`` (and half a foot forward) and crouch over it,
    hold, then come back."""
    support = RIGHT - trapper
    stance = gait.stance()
    side = 1.0 if trapper == LEFT else -1.0
    home = stance[trapper]
    # Forward as well as out. The stopped ball rests against the shank, over the toe, so the
    # foot first slides back from under it, barely lifted, then steps home: lifting it at once
    # would flick the ball on.
    out = FootPose(home.x_m + gait.foot_length_m / 2, home.y_m + side * reach_m, 0.0)
    withdrawn = FootPose(home.x_m, out.y_m, 0.0)
    spread = [out, stance[support]] if trapper == LEFT else [stance[support], out]
    on_support = gait.centre(stance[support])
    crouch = 0.1 * gait.leg.length_m
    return [
        Phase(gait.shift_s, on_support),
        Phase(gait.swing_s, on_support, trapper, out, gait.lift_m),
        Phase(0.5 * gait.step_s, gait.mid(*spread), pelvis_drop_m=crouch),
        Phase(gait.trap_hold_s, gait.mid(*spread), pelvis_drop_m=crouch),
        Phase(gait.shift_s, on_support),
        Phase(gait.swing_s, on_support, trapper, withdrawn, 0.2 * gait.lift_m),
        Phase(gait.swing_s, on_support, trapper, home, gait.lift_m),
        Phase(gait.shift_s, gait.mid(*stance)),
    ]


def hold_phases(gait: Gait, duration_s: float) -> list[Phase]:
    """Stand still in the stance for ``duration_s``."""
    return [Phase(duration_s, gait.mid(*gait.stance()))]


@dataclass(frozen=True)
class Primitive:
    """A primitive's public description and how to build its phases from its parameters."""

    spec: PrimitiveSpec
    phases: Callable[[dict[str, float]], list[Phase]]
    cop_feedback: bool = False


def _fraction(name: str, meaning: str) -> ParamSpec:
    return ParamSpec(name=name, min=0.0, max=1.0, unit="1", meaning=meaning)


def primitives(gait: Gait) -> dict[str, Primitive]:
    """Every primitive of a body with this gait, by name."""
    table: dict[str, Primitive] = {}
    for name, sign, lead in (("left", 1.0, LEFT), ("right", -1.0, RIGHT)):
        table |= _sided(gait, name, sign, lead)
    table["stand"] = Primitive(
        PrimitiveSpec(name="stand", module="idle", meaning="from any posture to the stance"),
        lambda p: hold_phases(gait, 0.5),
    )
    table["idle"] = Primitive(
        PrimitiveSpec(
            name="idle",
            module="idle",
            meaning="stand still",
            params=[ParamSpec(name="duration", min=0.1, max=5.0, unit="s", meaning="how long")],
        ),
        lambda p: hold_phases(gait, p["duration"]),
    )
    return table


KICK_YAW_OUT_RAD = 0.6
KICK_YAW_IN_RAD = 0.4
"""How far a kick may aim away from the support leg, and across in front of it: the swing
across asks the hip pitch for more than its speed limit sooner (1.3× at 0.4 rad)."""


def _sided(gait: Gait, name: str, sign: float, lead: int) -> dict[str, Primitive]:
    """The walking, kicking and trapping primitives led by the ``name`` foot."""
    stride, side, turn = gait.max_stride_m, gait.max_side_m, gait.max_turn_rad
    table: dict[str, Primitive] = {}
    table[f"forward_walk_{name}"] = _walk(
        f"forward_walk_{name}",
        f"one step forward, drifting {name}; {name} foot first",
        gait,
        lead,
        _fraction("stride", f"forward distance, × {stride:.3f} m"),
        _fraction("drift", f"sideways distance to the {name}, × {0.3 * stride:.3f} m"),
        lambda p: (stride * p["stride"], sign * 0.3 * stride * p["drift"], 0.0),
    )
    table[f"back_step_{name}"] = _walk(
        f"back_step_{name}",
        f"one step back, drifting {name}; {name} foot first (for a ball at the feet)",
        gait,
        lead,
        _fraction("back", f"backward distance, × {0.5 * stride:.3f} m"),
        _fraction("drift", f"sideways distance to the {name}, × {0.3 * stride:.3f} m"),
        lambda p: (-0.5 * stride * p["back"], sign * 0.3 * stride * p["drift"], 0.0),
    )
    table[f"curve_walk_{name}"] = _walk(
        f"curve_walk_{name}",
        f"one step forward turning {name}; {name} foot first",
        gait,
        lead,
        _fraction("stride", f"forward distance, × {0.8 * stride:.3f} m"),
        _fraction("turn", f"turn to the {name}, × {turn:.2f} rad"),
        lambda p: (0.8 * stride * p["stride"], 0.0, sign * turn * p["turn"]),
    )
    table[f"side_step_{name}"] = _walk(
        f"side_step_{name}",
        f"one step sideways to the {name}; {name} foot first",
        gait,
        lead,
        _fraction("side", f"sideways distance to the {name}, × {side:.3f} m"),
        _fraction("stride", f"forward distance, × {0.3 * stride:.3f} m"),
        lambda p: (0.3 * stride * p["stride"], sign * side * p["side"], 0.0),
    )
    table[f"kick_{name}"] = Primitive(
        PrimitiveSpec(
            name=f"kick_{name}",
            module="kick",
            meaning=f"kick with the {name} foot, standing on the other; its ankle roll takes "
            "the CoP feedback dθ/dt = −K (y_CoP − y0_CoP). The ball is expected "
            f"{KICK_SPOT_AHEAD_OF_TOE_M:.2f} m ahead of the toe on the foot's line. hip_yaw "
            "aims; swing sets how far the ball rolls, which a direction alone cannot: a pass "
            "must reach a partner 1–1.5 m away slowly enough to be trapped",
            params=[
                ParamSpec(
                    name="hip_yaw",
                    min=min(sign * KICK_YAW_OUT_RAD, -sign * KICK_YAW_IN_RAD),
                    max=max(sign * KICK_YAW_OUT_RAD, -sign * KICK_YAW_IN_RAD),
                    unit="rad",
                    meaning="hip yaw of the kicking leg: the swing direction, + to the left",
                ),
                ParamSpec(
                    name="swing",
                    min=KICK_SLOWEST_M_S,
                    max=math.floor(100 * fastest_kick_m_s(gait)) / 100,
                    unit="m/s",
                    meaning="speed of the kicking foot through the ball: the ball leaves at "
                    "about this speed and rolls further the higher it is (the max is what this "
                    "body's joint speed limits allow)",
                ),
            ],
        ),
        lambda p: kick_phases(gait, lead, p["hip_yaw"], p["swing"]),
        cop_feedback=True,
    )
    table[f"trap_{name}"] = Primitive(
        PrimitiveSpec(
            name=f"trap_{name}",
            module="trap",
            meaning=f"put the {name} foot out sideways and crouch behind it for "
            f"{gait.trap_hold_s:.1f} s, then stand again",
            params=[
                ParamSpec(
                    name="reach",
                    min=0.0,
                    max=round(gait.max_trap_reach_m, 3),
                    unit="m",
                    meaning=f"how far the {name} foot moves out to the {name}",
                )
            ],
        ),
        lambda p: trap_phases(gait, lead, p["reach"]),
    )
    return table


def _walk(
    name: str,
    meaning: str,
    gait: Gait,
    lead: int,
    first: ParamSpec,
    second: ParamSpec,
    displacement: Callable[[dict[str, float]], tuple[float, float, float]],
) -> Primitive:
    return Primitive(
        PrimitiveSpec(name=name, module="approach", meaning=meaning, params=[first, second]),
        lambda p: step_phases(gait, lead, *displacement(p)),
    )
