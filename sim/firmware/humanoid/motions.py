"""The humanoid's primitives as phase lists: walking steps, kick, trap, stand and idle.

Everything a motion needs is derived from the body's geometry (``Gait.from_body``): the step
period from the CoM height (an inverted pendulum's time constant), lengths from the leg length.
Walking parameters are fractions of the body's own largest stable step, so every body can use
its whole range and two bodies given the same parameters take different steps, as two robots
with their own motor parameters would.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

from schemas.commands import ParamSpec, PrimitiveSpec
from sim.firmware.humanoid.gait import GRAVITY_M_S2, LEFT, RIGHT, FootPose, Phase
from sim.firmware.humanoid.ik import LegGeometry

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

    @classmethod
    def from_body(
        cls,
        leg: LegGeometry,
        hip_half_width_m: float,
        com_height_m: float,
        foot_centre_x_m: float,
        foot_length_m: float,
    ) -> Gait:
        """A gait scaled to the body: lengths by leg length, times by the pendulum constant."""
        length = leg.length_m
        return cls(
            leg=leg,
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


def kick_phases(gait: Gait, kicker: int, hip_yaw_rad: float) -> list[Phase]:
    """Stand on one foot, lift the other, swing it back and through along ``hip_yaw_rad``."""
    support = RIGHT - kicker
    stance = gait.stance()
    home = stance[kicker]
    on_support = gait.centre(stance[support])
    c, s = math.cos(hip_yaw_rad), math.sin(hip_yaw_rad)
    back, through = -0.25 * gait.leg.length_m, 0.45 * gait.leg.length_m

    def along(distance_m: float, z_m: float) -> FootPose:
        return FootPose(home.x_m + c * distance_m, home.y_m + s * distance_m, hip_yaw_rad, z_m)

    lift = gait.kick_lift_m
    return [
        Phase(gait.shift_s, on_support),
        Phase(0.25, on_support, kicker, along(0.0, lift)),
        Phase(0.2, on_support, kicker, along(back, lift)),
        Phase(0.12, on_support, kicker, along(through, 0.4 * lift)),
        Phase(0.35, on_support, kicker, along(0.0, lift)),
        Phase(0.3, on_support, kicker, home),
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
            "the CoP feedback dθ/dt = −K (y_CoP − y0_CoP)",
            params=[
                ParamSpec(
                    name="hip_yaw",
                    min=-0.35,
                    max=0.35,
                    unit="rad",
                    meaning="hip yaw of the kicking leg: the swing direction, + to the left",
                )
            ],
        ),
        lambda p: kick_phases(gait, lead, p["hip_yaw"]),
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
