"""The rally's referee (the pass paper's round trips), pure: it reads ground truth only.

A **pass** is a kick by one robot after which the ball comes to rest within 0.15 m of a sole
of the other (the trap experiment's measure); a **round trip** is two passes in a row, there
and back. A kick whose ball comes to rest anywhere else is a failed pass: the rally goes on (a
robot may fetch the ball), but the run of passes starts again. The rally ends when the ball
leaves the field, a robot falls, or ``IDLE_S`` of sim time pass with no touch of the ball.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from orchestrator.trap.experiment import to_sole_m
from schemas.referee import BodyPose

NEAR_FOOT_M = 0.15
STOPPED_M_S = 0.05
IDLE_S = 60.0


@dataclass
class Pass:
    """One kick and where its ball came to rest."""

    kicker: str
    kicked_s: float
    receiver: str
    success: bool = False
    rest_s: float = 0.0
    rest_from_receiver_m: float = math.inf
    """The resting ball's distance to the receiver's nearest sole."""
    fastest_near_receiver_m_s: float = 0.0
    """The ball's top speed within 0.3 m of the receiver's soles (what a trap had to stop)."""


@dataclass
class Rally:
    """Every pass in order, and why the rally ended."""

    robots: tuple[str, str]
    field_m: tuple[float, float]
    sole_m: dict[str, tuple[float, float]]
    """Each robot's sole length and width: a ball's distance to a foot is to its sole."""
    passes: list[Pass] = field(default_factory=list)
    ended_by: str = ""
    last_touch_s: float = 0.0
    falls: int = 0
    path: list[tuple[float, float, float]] = field(default_factory=list)
    """The ball's (t, x, y) in every state (the top view)."""

    def on_kick(self, kicker: str, t_s: float) -> None:
        """A robot's kick started: a pass to the other one begins."""
        other = self.robots[1] if kicker == self.robots[0] else self.robots[0]
        self.passes.append(Pass(kicker, t_s, other))
        self.last_touch_s = t_s

    def on_touch(self, t_s: float) -> None:
        self.last_touch_s = t_s

    def on_fall(self, robot: str) -> None:
        self.falls += 1
        self.ended_by = self.ended_by or f"{robot} fell"

    def on_state(self, t_s: float, poses: dict[str, BodyPose], speed_m_s: float) -> None:
        """One ground-truth state: the ball's path, the open pass's outcome, the rally's end."""
        ball = poses.get("ball")
        if ball is None:
            return
        self.path.append((t_s, ball.x_m, ball.y_m))
        if abs(ball.x_m) > self.field_m[0] / 2 or abs(ball.y_m) > self.field_m[1] / 2:
            self.ended_by = self.ended_by or "the ball left the field"
        if t_s - self.last_touch_s > IDLE_S:
            self.ended_by = self.ended_by or f"{IDLE_S:.0f} s with no touch"
        open_pass = self.passes[-1] if self.passes and not self.passes[-1].rest_s else None
        if open_pass is None or t_s - open_pass.kicked_s < 1.0:
            return
        soles = [p for name, p in poses.items() if name.startswith(f"{open_pass.receiver}/")]
        size = self.sole_m[open_pass.receiver]
        near = min(
            (to_sole_m((ball.x_m, ball.y_m), [s.x_m, s.y_m, s.yaw_rad], size) for s in soles),
            default=math.inf,
        )
        if near <= 2 * NEAR_FOOT_M:
            open_pass.fastest_near_receiver_m_s = max(
                open_pass.fastest_near_receiver_m_s, speed_m_s
            )
        if speed_m_s < STOPPED_M_S:
            open_pass.rest_s, open_pass.rest_from_receiver_m = t_s, near
            open_pass.success = near <= NEAR_FOOT_M

    @property
    def round_trips(self) -> int:
        """The longest run of successful passes in a row, halved."""
        best = run = 0
        for p in self.passes:
            run = run + 1 if p.success else 0
            best = max(best, run)
        return best // 2

    @property
    def round_trip_s(self) -> list[float]:
        """Each round trip's sim time, from its first kick until the ball lies trapped back at
        the kicker's feet (pairs of successful passes in a row)."""
        times, run = [], 0
        for i, p in enumerate(self.passes):
            run = run + 1 if p.success else 0
            if run and run % 2 == 0:
                times.append(p.rest_s - self.passes[i - 1].kicked_s)
        return times

    def summary(self) -> dict[str, object]:
        judged = [p for p in self.passes if p.rest_s]
        return {
            "round_trips": self.round_trips,
            "round_trip_s_median": _median(self.round_trip_s),
            "passes": sum(p.success for p in self.passes),
            "kicks": len(self.passes),
            "falls": self.falls,
            "trap_rate": round(sum(p.success for p in judged) / max(len(judged), 1), 3),
            "kick_error_m_median": _median([p.rest_from_receiver_m for p in judged]),
            "ended_by": self.ended_by,
        }


def _median(values: list[float]) -> float | None:
    finite = sorted(v for v in values if math.isfinite(v))
    if not finite:
        return None
    mid = len(finite) // 2
    return round(finite[mid] if len(finite) % 2 else (finite[mid - 1] + finite[mid]) / 2, 3)
