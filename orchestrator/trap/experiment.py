"""The trap experiment (pass paper §3.3, Fig. 13): balls rolled at the robot, learn, then trap.

The experimenter is the person who rolls balls at the robot in the paper: the sim's
``roll_ball`` fixture starts the ball from 0.8–1.5 m ahead, ±0.4 m aside, aimed at a point of
the feet's line at 0.3–1.0 m/s on arrival (the speeds a kick delivers). It first shows the
robot where its traps stop a ball (``trap_calibrate``), lets it watch rolls (``trap_watch``) and
train (``trap_train``), then asks the selector for ``trap`` or the fixed-line baseline on unseen
rolls. The referee's success: within 1.5 s of arriving the ball lies within 0.15 m of a foot,
slower than 0.05 m/s, and the robot is up. Only this side reads ground truth.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from orchestrator.approach.experiment import FOOT_Y_M, KICK_SPOT_X_M, Point, Rig, in_world
from orchestrator.kick.experiment import POLE
from orchestrator.scenario import Start, run_trial
from schemas.learning import SelectorDecision
from schemas.tasks import TaskReport
from services.learner.trapping import CALIBRATION
from services.models.trap_predictor import LEFT, ReachCalibration
from sim import spec as spec_mod
from sim.world import load_world

ARRIVAL_X_M = KICK_SPOT_X_M
"""Where a trapped ball comes to rest ahead of the root: against the toes, where a kick would
find it; the ball has arrived when it crosses this line."""
START_AHEAD_M = (0.8, 1.5)
START_SIDE_M = 0.4
ARRIVAL_M_S = (0.3, 1.0)
NEAR_FOOT_M = 0.15
"""A trapped ball's centre lies this close to a sole (the referee's feet)."""
UNREACHABLE_MARGIN_M = (0.1, 0.3)
"""How far beyond the traps' reach an unreachable roll passes."""
SUCCESS_AFTER_S = 1.5
STOPPED_M_S = 0.05
PREDICTION_AT_S = 0.6
"""The time before arrival at which prediction errors are reported."""
POLE_AWAY_M = (-1.0, 2.0)
"""The kick layout's pole, out of the way and out of view behind the robot."""
_BALL = load_world("kick").ball
assert _BALL is not None, "the kick layout has a ball"
DECEL_M_S2 = _BALL.roll_decel_m_s2
"""The experimenter's ball rolls out at this deceleration (it knows its own ball)."""


@dataclass(frozen=True)
class Roll:
    """One ball rolled at the robot, in the frame of the robot at HOME facing +x."""

    start_xy_m: Point
    speed_m_s: float
    heading_rad: float
    aim_y_m: float
    reachable: bool


def random_roll(rng: np.random.Generator, max_reach_m: float, reachable: bool = True) -> Roll:
    """A roll from ahead, aimed within the traps' reach (or beyond it), arriving at 0.3–1 m/s."""
    start = np.array([rng.uniform(*START_AHEAD_M), rng.uniform(-START_SIDE_M, START_SIDE_M)])
    reach = FOOT_Y_M + max_reach_m
    if reachable:
        aim = rng.uniform(-reach, reach)
    else:
        aim = float(rng.choice([1.0, -1.0])) * (reach + rng.uniform(*UNREACHABLE_MARGIN_M))
    path = np.array([ARRIVAL_X_M, aim]) - start
    distance = float(np.hypot(*path))
    arrival = rng.uniform(*ARRIVAL_M_S)
    speed = math.sqrt(arrival**2 + 2.0 * DECEL_M_S2 * distance)
    heading = math.atan2(path[1], path[0])
    return Roll((float(start[0]), float(start[1])), speed, heading, float(aim), reachable)


def random_rolls(
    rng: np.random.Generator, max_reach_m: float, count: int, unreachable: int = 0
) -> list[Roll]:
    """``count`` reachable rolls and ``unreachable`` others, in a shuffled order."""
    rolls = [random_roll(rng, max_reach_m) for _ in range(count)]
    rolls += [random_roll(rng, max_reach_m, False) for _ in range(unreachable)]
    return [rolls[i] for i in rng.permutation(len(rolls))]


def roll_ball(rig: Rig, roll: Roll) -> None:
    """The robot at HOME, the pole away, the ball set rolling (the world waits for the robot)."""
    rig.place_at(roll.start_xy_m, {POLE: POLE_AWAY_M})
    x, y = in_world(roll.start_xy_m)
    rig.fixture("roll_ball", x, y, speed_m_s=roll.speed_m_s, heading_rad=roll.heading_rad)


def calibrate(rig: Rig, max_reach_m: float) -> list[TaskReport]:
    """Show the robot, episode by episode, where each trap stops a ball."""
    reports = []
    for episode, (trap, share) in enumerate(CALIBRATION):
        side = 1.0 if trap == LEFT else -1.0
        ball = (ARRIVAL_X_M, side * (FOOT_Y_M + share * max_reach_m))
        rig.place_at(ball, {POLE: POLE_AWAY_M})
        reports.append(rig.ask("trap_calibrate", episode))
    return reports


def arrival(track: np.ndarray) -> tuple[float, float] | None:
    """When and how far aside (HOME frame) the ball crossed the arrival line: T×4 rows of
    time, x, y, speed; None if it never did."""
    ahead = track[:, 1] - ARRIVAL_X_M
    crossed = np.nonzero(ahead <= 0.0)[0]
    if not len(crossed) or crossed[0] == 0:
        return None
    i = int(crossed[0])
    share = ahead[i - 1] / (ahead[i - 1] - ahead[i])
    t = track[i - 1, 0] + share * (track[i, 0] - track[i - 1, 0])
    return float(t), float(track[i - 1, 2] + share * (track[i, 2] - track[i - 1, 2]))


def trapped(track: np.ndarray, t_arrival_s: float, sole_m: tuple[float, float]) -> tuple[bool, str]:
    """The referee's verdict SUCCESS_AFTER_S after arrival, on HOME-frame rows of time, the
    ball's x, y and speed, and the left and right soles' centres and headings (x, y, yaw);
    ``sole_m`` is a sole's length and width: the ball's distance is to the nearest sole."""
    later = np.nonzero(track[:, 0] >= t_arrival_s + SUCCESS_AFTER_S)[0]
    if not len(later):
        return False, "the world stopped before the verdict"
    _, x, y, speed, *soles = track[int(later[0])]
    near = min(to_sole_m((x, y), soles[i : i + 3], sole_m) for i in (0, 3))
    ok = bool(speed < STOPPED_M_S and near <= NEAR_FOOT_M)
    return ok, f"{near:.2f} m from a foot at {speed:.2f} m/s"


def to_sole_m(ball: Point, sole: list[float], size_m: tuple[float, float]) -> float:
    """Distance from a point to a sole's rectangle (centre x, y and yaw; length, width)."""
    x, y, yaw = sole
    dx, dy = ball[0] - x, ball[1] - y
    along = abs(math.cos(yaw) * dx + math.sin(yaw) * dy) - size_m[0] / 2.0
    across = abs(-math.sin(yaw) * dx + math.cos(yaw) * dy) - size_m[1] / 2.0
    return math.hypot(max(along, 0.0), max(across, 0.0))


def sole_size_m(robot_spec: str) -> tuple[float, float]:
    """Length and width of a robot's sole: the rectangle of its force sensors."""
    foot = spec_mod.load(robot_spec).feet[0]
    xs, ys = zip(*foot.sensors_xy_m, strict=True)
    return max(xs) - min(xs), max(ys) - min(ys)


def lateral_m(reach: ReachCalibration, u_px: float) -> float:
    """The HOME-frame lateral position the robot's reach calibration gives an image u."""
    if u_px < (reach.left_u_px + reach.right_u_px) / 2.0:
        return FOOT_Y_M + (u_px - reach.left_u_px) / reach.left_px_per_m
    return -FOOT_Y_M - (u_px - reach.right_u_px) / reach.right_px_per_m


@dataclass
class TrapTrial:
    """One roll at the robot, as the referee and the selector saw it."""

    module: str
    roll: Roll
    ended: str = ""
    fell: bool = False
    success: bool = False
    verdict: str = ""
    arrival_s: float | None = None
    arrival_y_m: float | None = None
    decisions: list[SelectorDecision] = field(default_factory=list)
    dt_error_s: float | None = None
    dx_error_m: float | None = None
    errors: list[tuple[float, float, float]] = field(default_factory=list)
    """(true time left, |Δt|, |Δx|) of every prediction (Fig. 13)."""


def trap_trial(
    rig: Rig, module: str, roll: Roll, index: int, reach: ReachCalibration | None
) -> TrapTrial:
    """Trial ``index``: roll, request the module, judge (run again if a restart cuts it)."""
    episode = lambda: TrapEpisode(module, roll, reach)  # noqa: E731
    return run_trial(rig, f"{module} roll {index}", module, index, episode)


class TrapEpisode:
    """The trap's hooks: over when the selector ends the trap; the referee judges where the
    ball lies after it arrived, and scores the predictions against the arrival."""

    what = "the trap"

    def __init__(self, module: str, roll: Roll, reach: ReachCalibration | None) -> None:
        self.trial = TrapTrial(module, roll)
        self.reach = reach
        self.track = 0

    def initialise(self, rig: Rig) -> None:
        roll_ball(rig, self.trial.roll)

    def before_request(self, rig: Rig) -> None:
        self.track = len(rig.ball_track)

    def should_terminate(self, rig: Rig, start: Start) -> bool:
        return start.end(rig) is not None

    def judge(self, rig: Rig, start: Start) -> TrapTrial:
        trial = self.trial
        ended = start.end(rig)
        assert ended is not None
        trial.ended = ended.reason
        trial.decisions = rig.decisions[start.decisions :]
        trial.fell = rig.falls > start.falls
        rows = rig.track_since(self.track)
        crossing = arrival(rows)
        if crossing is not None:
            trial.arrival_s, trial.arrival_y_m = crossing
            ok, trial.verdict = trapped(rows, crossing[0], sole_size_m(rig.robot))
            trial.success = ok and not trial.fell
            if self.reach is not None:
                _score(trial, self.reach)
        else:
            trial.verdict = "the ball never arrived"
        return trial


def _score(trial: TrapTrial, reach: ReachCalibration) -> None:
    """Each prediction's errors against the referee's arrival; those nearest 0.6 s before."""
    assert trial.arrival_s is not None and trial.arrival_y_m is not None
    for d in trial.decisions:
        if d.chosen or d.outcome is not None:  # a trap or the end, not a prediction
            continue
        left = trial.arrival_s - d.values["t_s"]
        dt = abs(d.values["time_left_s"] - left)
        dx = abs(lateral_m(reach, d.values["arrival_u_px"]) - trial.arrival_y_m)
        trial.errors.append((left, dt, dx))
    near = [e for e in trial.errors if abs(e[0] - PREDICTION_AT_S) <= 0.15]
    if near:
        _, trial.dt_error_s, trial.dx_error_m = min(near, key=lambda e: abs(e[0] - PREDICTION_AT_S))
