"""The rally's referee (the pass paper's round trips), pure: it reads ground truth only.

A **pass** is a kick by one robot after which the *other* robot is the next to kick the ball
(having trapped it, or approached it wherever it came to rest) within ``PASS_WITHIN_S`` of sim
time, the kicker not touching the ball again in between (the paper's kick, trap, approach,
kick: Fig. 16). A **clean pass** is one whose ball came to rest within ``NEAR_FOOT_M`` of the
receiver's sole. A **round trip** is two passes in a row, there and back. A failed pass breaks
the run; the rally goes on. The rally ends when the ball leaves the field, a robot falls, or
``IDLE_S`` of sim time pass with no touch of the ball.

Of each kick it also measures what the pass needs of it: the heading of the ball against the
bearing to the receiver's feet, where the ball crossed the receiver's feet line (or lay short
of it), its speed on coming within reach of the receiver, and where it came to rest.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from orchestrator.trap.experiment import to_sole_m
from schemas.referee import BodyPose

NEAR_FOOT_M = 0.15
STOPPED_M_S = 0.05
IDLE_S = 60.0
PASS_WITHIN_S = 30.0
KICK_CONTACT_S = 1.5
"""A kicker's touches of the ball this soon after its kick start, or before the ball has rolled
``HEADING_AFTER_M``, are the kick itself (a slow swing meets the ball later)."""
HEADING_AFTER_M = 0.15
"""The kicked ball's heading is measured once it has rolled this far."""
REACH_M = 2 * NEAR_FOOT_M
"""Within this of the receiver's soles the ball has arrived (its arrival speed)."""


@dataclass
class Pass:
    """One kick, what became of it, and how the ball went."""

    kicker: str
    kicked_s: float
    receiver: str
    success: bool = False
    """The receiver kicked next, in time, the kicker never touching the ball in between."""
    resolved_s: float = 0.0
    """When it was judged (the next kick, or the time limit); 0 while open."""
    why: str = ""
    """A failed pass's reason."""
    rest_s: float = 0.0
    rest_from_receiver_m: float = math.inf
    """The resting ball's distance to the receiver's nearest sole."""
    fastest_near_receiver_m_s: float = 0.0
    """The ball's top speed within ``REACH_M`` of the receiver's soles (what a trap stops)."""
    arrival_m_s: float | None = None
    """The ball's speed when it first came within ``REACH_M`` of the receiver's soles."""
    heading_error_rad: float | None = None
    """The ball's heading less the bearing from where it lay to the receiver's feet."""
    lateral_m: float | None = None
    """Where the ball crossed the receiver's feet line, from the feet's middle (+ left of the
    receiver), or lay short of it."""
    touched_by_kicker: bool = False
    rolled: bool = False
    """The ball has rolled ``HEADING_AFTER_M`` from where it lay at the kick: it was kicked."""
    start_xy_m: tuple[float, float] | None = None
    target_xy_m: tuple[float, float] | None = None
    """The receiver's feet's middle at the kick."""

    @property
    def clean(self) -> bool:
        return self.success and self.rest_from_receiver_m <= NEAR_FOOT_M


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
    robot_paths: dict[str, list[tuple[float, float]]] = field(default_factory=dict)
    """Each robot's feet's middle over the rally (the top view)."""
    both_went: int = 0
    """Times both robots went for the ball at once."""
    _poses: dict[str, BodyPose] = field(default_factory=dict)
    _going: dict[str, bool] = field(default_factory=dict)

    def on_kick(self, kicker: str, t_s: float) -> None:
        """A robot's kick started: it judges the open pass, and a pass to the other begins."""
        other = self.robots[1] if kicker == self.robots[0] else self.robots[0]
        open_pass = self._open()
        if open_pass is not None:
            if kicker != open_pass.receiver:
                self._fail(open_pass, t_s, "the kicker kicked again")
            elif open_pass.touched_by_kicker:
                self._fail(open_pass, t_s, "the kicker touched it again")
            else:
                open_pass.success, open_pass.resolved_s = True, t_s
        ball = self._poses.get("ball")
        start = None if ball is None else (ball.x_m, ball.y_m)
        self.passes.append(
            Pass(kicker, t_s, other, start_xy_m=start, target_xy_m=self._feet(other))
        )
        self.last_touch_s = t_s

    def on_touch(self, robot: str, t_s: float) -> None:
        self.last_touch_s = t_s
        open_pass = self._open()
        if open_pass is None or robot != open_pass.kicker or not open_pass.rolled:
            return
        if t_s - open_pass.kicked_s > KICK_CONTACT_S:
            open_pass.touched_by_kicker = True

    def on_fall(self, robot: str) -> None:
        self.falls += 1
        self.ended_by = self.ended_by or f"{robot} fell"

    def on_going(self, robot: str, going: bool) -> None:
        """Whether ``robot`` goes for the ball (its module is an approach); both at once count."""
        before = all(self._going.get(r, False) for r in self.robots)
        self._going[robot] = going
        if not before and all(self._going.get(r, False) for r in self.robots):
            self.both_went += 1

    def on_state(self, t_s: float, poses: dict[str, BodyPose], speed_m_s: float) -> None:
        """One ground-truth state: the ball's path, the open pass's measures, the rally's end."""
        ball = poses.get("ball")
        if ball is None:
            return
        self._poses = poses
        self.path.append((t_s, ball.x_m, ball.y_m))
        for robot in self.robots:
            feet = self._feet(robot)
            if feet is not None:
                self.robot_paths.setdefault(robot, []).append(feet)
        if abs(ball.x_m) > self.field_m[0] / 2 or abs(ball.y_m) > self.field_m[1] / 2:
            self.ended_by = self.ended_by or "the ball left the field"
        if t_s - self.last_touch_s > IDLE_S:
            self.ended_by = self.ended_by or f"{IDLE_S:.0f} s with no touch"
        open_pass = self._open()
        if open_pass is None:
            return
        if t_s - open_pass.kicked_s > PASS_WITHIN_S:
            self._fail(open_pass, t_s, f"no kick by {open_pass.receiver} in {PASS_WITHIN_S:.0f} s")
            return
        self._measure(open_pass, t_s, (ball.x_m, ball.y_m), speed_m_s)

    def _measure(self, p: Pass, t_s: float, ball: tuple[float, float], speed_m_s: float) -> None:
        """Heading, crossing of the feet line, arrival and rest of the open pass's ball."""
        if p.start_xy_m is None:  # no state before the kick: the ball lay where first seen
            p.start_xy_m = ball
        if not p.rolled:
            dx, dy = ball[0] - p.start_xy_m[0], ball[1] - p.start_xy_m[1]
            p.rolled = math.hypot(dx, dy) >= HEADING_AFTER_M
            if p.rolled and p.target_xy_m is not None:
                tx, ty = p.target_xy_m[0] - p.start_xy_m[0], p.target_xy_m[1] - p.start_xy_m[1]
                p.heading_error_rad = _wrap(math.atan2(dy, dx) - math.atan2(ty, tx))
        soles = self._soles(p.receiver)
        size = self.sole_m[p.receiver]
        near = min(
            (to_sole_m(ball, [s.x_m, s.y_m, s.yaw_rad], size) for s in soles), default=math.inf
        )
        frame = self._receiver_frame(p.receiver, ball)
        if (
            frame is not None
            and p.lateral_m is None
            and frame[0] <= 0.0
            and t_s - p.kicked_s >= 0.5
        ):
            p.lateral_m = frame[1]  # crossed the feet line
        if near <= REACH_M:
            p.fastest_near_receiver_m_s = max(p.fastest_near_receiver_m_s, speed_m_s)
            if p.arrival_m_s is None and t_s - p.kicked_s >= 0.5:
                p.arrival_m_s = speed_m_s
        if speed_m_s < STOPPED_M_S and p.rolled and not p.rest_s:
            p.rest_s, p.rest_from_receiver_m = t_s, near
            if p.lateral_m is None and frame is not None:
                p.lateral_m = frame[1]  # lay short of the feet line

    def _soles(self, robot: str) -> list[BodyPose]:
        return [p for name, p in self._poses.items() if name.startswith(f"{robot}/")]

    def _feet(self, robot: str) -> tuple[float, float] | None:
        soles = self._soles(robot)
        if not soles:
            return None
        return (sum(s.x_m for s in soles) / len(soles), sum(s.y_m for s in soles) / len(soles))

    def _receiver_frame(self, robot: str, ball: tuple[float, float]) -> tuple[float, float] | None:
        """The ball ahead of (+) and to the left of (+) the robot's feet's middle."""
        soles, feet = self._soles(robot), self._feet(robot)
        if feet is None:
            return None
        yaw = math.atan2(
            sum(math.sin(s.yaw_rad) for s in soles), sum(math.cos(s.yaw_rad) for s in soles)
        )
        dx, dy = ball[0] - feet[0], ball[1] - feet[1]
        return (math.cos(yaw) * dx + math.sin(yaw) * dy, -math.sin(yaw) * dx + math.cos(yaw) * dy)

    def _open(self) -> Pass | None:
        return self.passes[-1] if self.passes and not self.passes[-1].resolved_s else None

    @staticmethod
    def _fail(p: Pass, t_s: float, why: str) -> None:
        p.success, p.resolved_s, p.why = False, t_s, why

    @property
    def round_trips(self) -> int:
        """The longest run of passes in a row, halved."""
        best = run = 0
        for p in self.passes:
            if p.resolved_s:
                run = run + 1 if p.success else 0
                best = max(best, run)
        return best // 2

    @property
    def round_trip_s(self) -> list[float]:
        """Each round trip's sim time, from its first kick until the ball, passed back, is kicked
        by the robot that kicked it first (pairs of passes in a row)."""
        times, run = [], 0
        for i, p in enumerate(self.passes):
            run = run + 1 if p.success else 0
            if run and run % 2 == 0:
                times.append(p.resolved_s - self.passes[i - 1].kicked_s)
        return times

    def summary(self) -> dict[str, object]:
        resolved = [p for p in self.passes if p.resolved_s]
        passes = [p for p in resolved if p.success]
        return {
            "round_trips": self.round_trips,
            "round_trip_s_median": _median(self.round_trip_s),
            "passes": len(passes),
            "clean_passes": sum(p.clean for p in passes),
            "kicks": len(self.passes),
            "pass_rate": round(len(passes) / max(len(resolved), 1), 3),
            "kick_heading_error_rad_median": _median(
                [abs(p.heading_error_rad) for p in self.passes if p.heading_error_rad is not None]
            ),
            "kick_lateral_m_p90": _quantile(
                [abs(p.lateral_m) for p in self.passes if p.lateral_m is not None], 0.9
            ),
            "arrival_speed_m_s_median": _median(
                [p.arrival_m_s for p in self.passes if p.arrival_m_s is not None]
            ),
            "rest_from_receiver_m_median": _median([p.rest_from_receiver_m for p in self.passes]),
            "both_went": self.both_went,
            "falls": self.falls,
            "ended_by": self.ended_by,
        }


def _wrap(angle_rad: float) -> float:
    return (angle_rad + math.pi) % (2 * math.pi) - math.pi


def _quantile(values: list[float], q: float) -> float | None:
    """The ``q`` quantile (nearest rank) of the finite values; None when there are none."""
    finite = sorted(v for v in values if math.isfinite(v))
    if not finite:
        return None
    return round(finite[min(len(finite) - 1, math.ceil(q * len(finite)) - 1)], 3)


def _median(values: list[float]) -> float | None:
    finite = sorted(v for v in values if math.isfinite(v))
    if not finite:
        return None
    mid = len(finite) // 2
    return round(finite[mid] if len(finite) % 2 else (finite[mid - 1] + finite[mid]) / 2, 3)
