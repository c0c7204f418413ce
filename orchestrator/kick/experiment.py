"""The kick experiment (pass paper §3.2, Figs. 10–11): kick at a pole, learn, then aim.

The experimenter puts the robot at HOME, the ball at a kicking position (within what the
approach delivers) and the 10 cm pole 0.8–1.5 m ahead, ±0.4 m sideways. A learning trial asks
the learner to watch (``kick_watch``) and the selector for ``kick_learn``; the learner's report
carries the kick's error in the robot's own view. An evaluation trial asks for ``kick`` or a
baseline and the referee judges where the ball passed the pole (only this side reads ground
truth). Every decision is taken at the robot's gate, as in the approach experiment.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from orchestrator.approach.experiment import FOOT_Y_M, KICK_SPOT_X_M, Point, Rig
from orchestrator.scenario import Start, run_trial
from schemas.learning import SelectorDecision
from schemas.modules import Outcome
from schemas.tasks import TaskReport
from services.learner.kicking import KICK_TASK, WATCHING
from services.perception.kick_trace import KickTrace

POLE = "pole"
"""The kick layout's pole (an obstacle the experimenter moves)."""
BALL_JITTER_M = (0.02, 0.015)
"""Largest offset of the ball from the kicking position, ahead and sideways: inside the
approach's kicking zone (0.09–0.19 m ahead, ±0.035 m of the foot's line)."""
POLE_AHEAD_M = (0.8, 1.5)
POLE_SIDE_M = 0.4
HIT_M = 0.08
"""A kick hits when the ball's path passes this close to the pole's centre."""
CONTACT_M = 0.15
"""Ball centre to pole centre below which the path may bend on the pole (half its 0.1 m width,
the ball's 0.04 m radius and a margin): the path is judged on the way there."""
LINE_M = 0.3
"""The stretch of free path whose straight line is extended to the pole."""
ARRIVAL_M_S = (0.3, 1.0)
"""Speeds at the partner that a trap can stop."""


@dataclass(frozen=True)
class KickPlacement:
    """The ball and the pole for one kick, in the frame of the robot at HOME facing +x."""

    ball_xy_m: Point
    pole_xy_m: Point


def random_kick_placement(
    rng: np.random.Generator,
    foot: float | None = None,
    pole_side_m: tuple[float, float] = (-POLE_SIDE_M, POLE_SIDE_M),
) -> KickPlacement:
    """The ball at a foot's kicking position (jittered; ``foot`` +1 left, -1 right, else
    either), the pole ahead and aside (within ``pole_side_m``)."""
    side = float(rng.choice([1.0, -1.0])) if foot is None else foot
    ball = (
        KICK_SPOT_X_M + rng.uniform(-BALL_JITTER_M[0], BALL_JITTER_M[0]),
        side * FOOT_Y_M + rng.uniform(-BALL_JITTER_M[1], BALL_JITTER_M[1]),
    )
    pole = (rng.uniform(*POLE_AHEAD_M), rng.uniform(*pole_side_m))
    return KickPlacement(ball, pole)


def learning_placements(rng: np.random.Generator, count: int) -> list[KickPlacement]:
    """Placements for learning that vary the way the experimenter varies them: in blocks of
    six, each foot with the pole in each third of the sideways range, in a shuffled order, so
    every kind of kick comes up early and again (an inverse model learns only what it saw)."""
    third = 2.0 * POLE_SIDE_M / 3.0
    kinds = [(foot, k) for foot in (1.0, -1.0) for k in range(3)]
    placements: list[KickPlacement] = []
    while len(placements) < count:
        for i in rng.permutation(len(kinds)):
            foot, k = kinds[i]
            low = -POLE_SIDE_M + k * third
            placements.append(random_kick_placement(rng, foot, (low, low + third)))
    return placements[:count]


@dataclass(frozen=True)
class KickVerdict:
    """Where the kicked ball passed the pole, as the referee saw it."""

    miss_m: float
    """Distance of the ball's path from the pole's centre."""
    speed_m_s: float
    """The ball's speed as it reached the pole (0 when it stopped short)."""
    reached: bool
    """The ball got to the pole's distance."""
    detail: str

    @property
    def hit(self) -> bool:
        return self.reached and self.miss_m <= HIT_M


def judge_kick(track: np.ndarray, pole_xy_m: Point) -> KickVerdict:
    """The verdict on a ball track (T×3: x, y, speed; the pole's frame) and the pole.

    The path is judged up to where it comes within CONTACT_M of the pole: the straight line
    through its last LINE_M is extended to the pole, so a ball stopped or deflected by the pole
    is judged by where it was heading.
    """
    pole = np.asarray(pole_xy_m, dtype=np.float64)
    xy, speed = track[:, :2], track[:, 2]
    distance = np.hypot(*(xy - pole).T)
    near = np.nonzero(distance < CONTACT_M)[0]
    end = int(near[0]) + 1 if len(near) else len(xy)
    path = xy[:end]
    travelled = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(path, axis=0).T))])
    if travelled[-1] < 0.05:
        return KickVerdict(float(distance[0]), 0.0, False, "the ball did not move")
    tail = path[travelled >= travelled[-1] - LINE_M]
    heading = tail[-1] - tail[0]
    heading /= max(float(np.hypot(*heading)), 1e-9)
    rel = pole - tail[-1]
    along = float(rel @ heading)
    lateral = abs(float(heading[0] * rel[1] - heading[1] * rel[0]))
    if len(near):
        return KickVerdict(
            lateral, float(speed[end - 1]), True, f"at the pole, {lateral:.3f} m off"
        )
    if along <= 0.0:
        closest = int(np.argmin(distance))
        miss = float(distance[closest])
        return KickVerdict(miss, float(speed[closest]), True, f"passed {miss:.3f} m from the pole")
    short = float(np.hypot(along, lateral))
    return KickVerdict(short, 0.0, False, f"stopped {short:.2f} m short of the pole")


@dataclass
class KickTrial:
    """One kick from one placement, as the robot, the referee and the selector saw it."""

    module: str
    placement: KickPlacement
    ended: str = ""
    fell: bool = False
    verdict: KickVerdict | None = None
    decision: SelectorDecision | None = None
    error_px: float = math.nan
    """The learner's own error: pole to where the trace crossed its row (learning trials)."""
    trace: KickTrace = field(default_factory=KickTrace)


def kick_trial(
    rig: Rig, module: str, placement: KickPlacement, index: int, learn: bool
) -> KickTrial:
    """Trial ``index``: place, (have the learner watch,) request the kick, judge it (run again
    from the placement if a restart cuts it)."""
    episode = lambda: KickEpisode(module, placement, index, learn)  # noqa: E731
    return run_trial(rig, f"{module} kick {index}", module, index, episode)


class KickEpisode:
    """The kick's hooks: over when the selector ends the kick (and, while learning, once the
    learner reported what it saw); the referee judges the ball's path at the pole."""

    what = "the kick"

    def __init__(self, module: str, placement: KickPlacement, index: int, learn: bool) -> None:
        self.trial = KickTrial(module, placement)
        self.index, self.learn = index, learn
        self.reports = self.track = 0

    def initialise(self, rig: Rig) -> None:
        rig.place_at(self.trial.placement.ball_xy_m, {POLE: self.trial.placement.pole_xy_m})

    def before_request(self, rig: Rig) -> None:
        if self.learn:
            rig.ask(KICK_TASK, self.index, reason=WATCHING)
        self.reports = len(rig.reports)
        rig.watch, self.track = self.trial.trace, len(rig.ball_track)

    def report(self, rig: Rig) -> TaskReport | None:
        """The learner's report on the kick (not the one that it is watching)."""
        return next((r for r in rig.reports[self.reports :] if r.reason != WATCHING), None)

    def should_terminate(self, rig: Rig, start: Start) -> bool:
        decision = start.end(rig)
        kicked = decision is not None and decision.outcome == Outcome.kicked
        return decision is not None and (not self.learn or not kicked or bool(self.report(rig)))

    def judge(self, rig: Rig, start: Start) -> KickTrial:
        trial = self.trial
        rig.watch = None
        trial.decision = start.end(rig)
        assert trial.decision is not None
        trial.fell = rig.falls > start.falls
        trial.ended = "fell" if trial.fell else trial.decision.reason
        learned = self.report(rig)
        if learned is not None and "error_px" in learned.metrics:
            trial.error_px = learned.metrics["error_px"]
        if trial.decision.outcome == Outcome.kicked:
            pole = trial.placement.pole_xy_m
            trial.verdict = judge_kick(rig.track_since(self.track)[:, 1:4], pole)
        return trial
