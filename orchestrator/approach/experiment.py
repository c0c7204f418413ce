"""The approach experiment (pass paper §3.1, Fig. 7): babble, calibrate, learn, approach trials.

The orchestrator is the experimenter: it places the robot, the ball and the partner (a pole)
through the sim's fixtures, asks the learner to babble, calibrate and save, and sends the
selector ``approach`` requests. Success is the referee's: after a primitive, the ball lies in
the kicking zone of a foot and the partner is within ±10° of straight ahead; a trial fails on a
fall, on the selector stopping elsewhere (arrived, search) or after 30 primitives. Only this side
reads ground truth.

:class:`Rig` is bus-agnostic: ``pump`` lets time pass (a spin of the orchestrator's node over
zenoh, or one round of an in-process graph). Every decision is taken at the robot's gate
(:mod:`orchestrator.gate`): at the end of a primitive, with the world standing still, so a
seed gives one run over any bus.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from orchestrator.gate import Gate
from orchestrator.restarts import Restarts
from orchestrator.scenario import Start, run_trial
from schemas import keys
from schemas.commands import FixtureAction, PrimitiveStatus, SimFixture
from schemas.cues import VisionCues
from schemas.learning import ModelAnnouncement, ModuleRequest, SelectorDecision
from schemas.referee import BodyPose, RefereeEvent, RefereeState
from schemas.tasks import Task, TaskReport, TaskRequest
from services.learner.babbling import RECEIVER_LABELS
from services.perception.cues import OwnBody, ball_px, receiver_px
from services.perception.kick_trace import KickTrace
from services.runtime import Node
from sim.world import load_world

HOME = load_world("approach").robots[0].xy_m
"""Where the robot stands at the start of every episode and trial: the layout's start."""
PARTNER = "partner"
KICK_SPOT_X_M = 0.13
"""Ball centre ahead of the robot's root when the experimenter holds it for a kick: a few cm in
front of the toes (the toes are 0.05 m ahead, the ball's radius 0.04 m)."""
FOOT_Y_M = 0.045
"""Lateral offset of each foot's centre from the root in the stance."""
ZONE_X_M = (0.09, 0.19)
ZONE_HALF_Y_M = 0.035
"""The kicking zone of a foot: ball centre this far ahead of the root, and this close sideways
to the foot's centre line."""
PARTNER_BEARING_RAD = math.radians(10.0)
BABBLE_BALL_RANGE_M = (0.2, 1.3)
BABBLE_BEARING_RAD = math.radians(40.0)
"""Where the ball is put while babbling: a little inside the trials' 0.3–1.5 m, ±45°. Babbling
over the trials' whole range and beyond (0.15–1.6 m, ±45°, on a 6 m wide field) spread the
same 480 primitives thinner where approaches end: hoap1 0.60 (seed 0, 20 trials), and still
0.70 with the sim's old 0.5 render scale; this range gives 0.90 with the 0.4 render scale."""
WALKING = frozenset(
    f"{kind}_{side}"
    for kind in ("forward_walk", "back_step", "curve_walk", "side_step")
    for side in ("left", "right")
)


TRACK_COLUMNS = 10
"""A ``Rig.ball_track`` row: time, the ball's x, y and speed, each sole's x, y and yaw."""


@dataclass(frozen=True)
class Placement:
    """Ball and partner for one trial, in the frame of the robot at HOME facing +x."""

    ball_xy_m: tuple[float, float]
    partner_xy_m: tuple[float, float]


def random_placement(
    rng: np.random.Generator,
    ball_range_m: tuple[float, float] = (0.3, 1.5),
    bearing_rad: float = math.radians(45.0),
    partner_range_m: tuple[float, float] = (1.0, 2.0),
    partner_spread_rad: float = math.radians(30.0),
) -> Placement:
    """Ball at 0.3–1.5 m and ±45°; partner 1–2 m beyond it, within ±30° of the robot→ball line."""
    d, b = rng.uniform(*ball_range_m), rng.uniform(-bearing_rad, bearing_rad)
    ball = (d * math.cos(b), d * math.sin(b))
    pd, pb = rng.uniform(*partner_range_m), b + rng.uniform(-partner_spread_rad, partner_spread_rad)
    return Placement(ball, (ball[0] + pd * math.cos(pb), ball[1] + pd * math.sin(pb)))


def in_world(xy: tuple[float, float]) -> tuple[float, float]:
    """A HOME-frame point in world coordinates."""
    return (HOME[0] + xy[0], HOME[1] + xy[1])


def judge(robot: BodyPose, ball: BodyPose, partner: BodyPose) -> tuple[bool, str]:
    """The referee's verdict: ball in a foot's kicking zone, partner within ±10° ahead."""
    c, s = math.cos(robot.yaw_rad), math.sin(robot.yaw_rad)
    dx, dy = ball.x_m - robot.x_m, ball.y_m - robot.y_m
    ahead, left = c * dx + s * dy, -s * dx + c * dy
    in_zone = ZONE_X_M[0] <= ahead <= ZONE_X_M[1] and any(
        abs(left - side * FOOT_Y_M) <= ZONE_HALF_Y_M for side in (1.0, -1.0)
    )
    bearing = math.atan2(partner.y_m - robot.y_m, partner.x_m - robot.x_m) - robot.yaw_rad
    bearing = math.atan2(math.sin(bearing), math.cos(bearing))
    aligned = abs(bearing) <= PARTNER_BEARING_RAD
    return in_zone and aligned, (
        f"ball {ahead:.3f} m ahead, {left:+.3f} m left; partner at {math.degrees(bearing):+.1f}°"
    )


@dataclass
class Trial:
    """One approach from one placement, as the referee and the selector saw it."""

    module: str
    placement: Placement
    success: bool = False
    primitives: int = 0
    fell: bool = False
    ended: str = ""
    verdict: str = ""
    ball_track_px: list[Point] = field(default_factory=list)
    receiver_track_px: list[Point] = field(default_factory=list)
    decisions: list[SelectorDecision] = field(default_factory=list)
    trace: list[dict[str, object]] = field(default_factory=list)
    """After each primitive: what was chosen (and why) and the referee's verdict."""


Point = tuple[float, float]


def _point(xy: np.ndarray | None) -> Point | None:
    return None if xy is None else (float(xy[0]), float(xy[1]))


class ExperimentError(RuntimeError):
    """The graph did not answer in time."""


class Rig:
    """The experimenter's hands (fixtures, tasks, module requests) and eyes (referee)."""

    def __init__(
        self,
        node: Node,
        world: str,
        robot: str,
        pump: Callable[[], object],
        height_px: float,
        timeout_s: float = 120.0,
    ) -> None:
        self.node, self.world, self.robot, self._pump = node, world, robot, pump
        self.timeout_s, self.height_px = timeout_s, height_px
        self.fixtures = node.publisher(keys.fixture(world), SimFixture)
        self.tasks = node.publisher(keys.task(world, robot), TaskRequest)
        self.requests = node.publisher(keys.module_request(world, robot), ModuleRequest)
        self.poses: dict[str, BodyPose] = {}
        self.ball_track: list[tuple[float, ...]] = []
        """Ground truth in every referee state: sim time, the ball's x, y (world) and speed,
        and the centre and heading of the robot's left and right soles (x, y, yaw each)."""
        self.reports: list[TaskReport] = []
        self.models: list[ModelAnnouncement] = []
        self.decisions: list[SelectorDecision] = []
        self.statuses: list[PrimitiveStatus] = []
        self.falls = 0
        self.tracks: list[tuple[Point | None, Point | None]] = []
        self.watch: KickTrace | None = None
        """The ball's trace in the robot's view while the experimenter keeps one."""
        self.own = OwnBody()
        """Where the robot sees itself (its maps'), left out of the receiver track."""
        node.subscribe(keys.referee_state(world), RefereeState, self._on_state)
        node.subscribe(keys.referee_event(world), RefereeEvent, self._on_event)
        node.subscribe(keys.task_report(world, robot), TaskReport, self.reports.append)
        node.subscribe(keys.models(world, robot), ModelAnnouncement, self.models.append)
        node.subscribe(keys.decision(world, robot), SelectorDecision, self.decisions.append)
        node.subscribe(keys.primitive_status(world, robot), PrimitiveStatus, self._on_status)
        node.subscribe(keys.cues(world, robot), VisionCues, self._on_cues)
        self.gate = Gate(node, self.fixtures, world, robot)
        self.restarts = Restarts(node, world, self._pump)
        self._gated = False

    def pump(self) -> None:
        """Let the graph work a little (Interrupted when a service went away meanwhile)."""
        self.restarts.pump()

    # --- eyes ---------------------------------------------------------------------------
    def _on_state(self, state: RefereeState) -> None:
        self.poses = {b.name: b for b in state.bodies}
        ball = self.poses.get("ball")
        if ball is not None:
            speed = math.hypot(*state.ball_velocity_m_s)
            feet = [self.poses.get(f"{self.robot}/{side}_foot") for side in ("left", "right")]
            soles = [v for f in feet for v in ((f.x_m, f.y_m, f.yaw_rad) if f else (math.nan,) * 3)]
            self.ball_track.append((state.stamp_s, ball.x_m, ball.y_m, speed, *soles))

    def track_since(self, index: int) -> np.ndarray:
        """``ball_track`` from row ``index`` on, as a T×10 array with every position in the
        frame of HOME (the robot's start, facing +x)."""
        rows = np.array(self.ball_track[index:], dtype=np.float64).reshape(-1, TRACK_COLUMNS)
        rows[:, [1, 4, 7]] -= HOME[0]
        rows[:, [2, 5, 8]] -= HOME[1]
        return rows

    def _on_event(self, event: RefereeEvent) -> None:
        if event.kind == "fall" and event.robot == self.robot:
            self.falls += 1

    def _on_status(self, status: PrimitiveStatus) -> None:
        if status.state not in ("running", "queued"):
            self.statuses.append(status)

    def _on_cues(self, cues: VisionCues) -> None:
        """Where the ball and the receiver were seen at the end of each primitive (Fig. 7);
        every frame's ball to the watched trace, while one is kept (Fig. 11)."""
        if self.watch is not None:
            self.watch.add(cues)
        if cues.last_of_command:
            ball = ball_px(cues)
            receiver = receiver_px(cues, RECEIVER_LABELS, self.height_px, self.own)
            self.tracks.append((_point(ball), _point(receiver)))

    def wait(self, done: Callable[[], bool], what: str) -> None:
        """Pump until ``done()``; ExperimentError after ``timeout_s`` wall seconds."""
        end = time.monotonic() + self.timeout_s
        while not done():
            if time.monotonic() > end:
                raise ExperimentError(f"timed out waiting for {what}")
            self.pump()

    # --- hands --------------------------------------------------------------------------
    def fixture(
        self, action: FixtureAction, x_m: float, y_m: float, target: str = "", **motion: float
    ) -> None:
        """Apply a fixture (``motion``: its speed and heading) and wait for the sim's ack."""
        message = SimFixture(
            seq=self.fixtures.next_seq(), action=action, target=target, x_m=x_m, y_m=y_m, **motion
        )
        ack = self.gate.apply(message, self.pump, self.timeout_s)
        if not ack.ok:
            raise ExperimentError(f"{action} refused: {ack.reason}")

    def place(self, placement: Placement) -> None:
        """The robot at HOME facing +x, then the ball and the partner (its commands gated)."""
        self.place_at(placement.ball_xy_m, {PARTNER: placement.partner_xy_m})

    def place_at(self, ball_xy_m: Point, obstacles: dict[str, Point]) -> None:
        """The robot at HOME facing +x (its commands gated), the ball and the named obstacles
        at these HOME-frame points."""
        if not self._gated:
            self.fixture("gate_robot", *HOME, target=self.robot)
            self._gated = True
        self.fixture("place_robot", *HOME, target=self.robot)
        self.fixture("place_ball", *in_world(ball_xy_m))
        for name, xy in obstacles.items():
            self.fixture("place_obstacle", *in_world(xy), target=name)

    def task(
        self,
        task: Task,
        episode: int,
        placement: Placement | None = None,
        max_actions: int = 0,
        seed: int = 0,
    ) -> TaskReport:
        """Place (when given) and ask the learner for a task; its report (the episode is run
        again from the placement if a restart cuts it)."""
        tries = [-1]

        def attempt() -> TaskReport:
            tries[0] += 1
            if placement is not None:
                self.place(placement)
            return self.ask(task, episode, seed, attempt=tries[0], max_actions=max_actions)

        return self.restarts.run(f"the learner's {task} {episode}", attempt)

    def ask(
        self,
        task: Task,
        episode: int,
        seed: int = 0,
        reason: str = "",
        attempt: int = 0,
        max_actions: int = 0,
    ) -> TaskReport:
        """Ask the learner for a task on the world as it is, within a step (no placement, no
        retry of its own), and wait for its first report of the episode and attempt (with
        ``reason``, when given)."""
        request = TaskRequest(
            robot=self.robot,
            task=task,
            episode=episode,
            max_actions=max_actions,
            seed=seed,
            attempt=attempt,
        )
        seen = len(self.reports)

        def found() -> TaskReport | None:
            return next(
                (
                    r
                    for r in self.reports[seen:]
                    if r.episode == episode and r.attempt == attempt and reason in ("", r.reason)
                ),
                None,
            )

        ask = lambda: self.tasks.put(  # noqa: E731
            request.model_copy(update={"seq": self.tasks.next_seq()})
        )
        ask()
        done = lambda: found() is not None  # noqa: E731
        self.gate.run(self.pump, done, done, self.timeout_s, f"the learner's {task}", ask)
        report = found()
        assert report is not None
        return report

    def request(self, module: str, trial: int = 0) -> None:
        self.requests.put(
            ModuleRequest(
                seq=self.requests.next_seq(), robot=self.robot, module=module, trial=trial
            )
        )


def learn(rig: Rig, primitives: int, seed: int, per_episode: int = 8) -> tuple[int, float]:
    """Calibrate both kicking positions, babble ``primitives`` walking primitives, train.

    Returns the samples the maps were trained on and the learning wall time.
    """
    started = time.monotonic()
    rng = np.random.default_rng(seed)
    for episode, side in enumerate((1.0, -1.0)):
        rig.task("calibrate", episode, Placement((KICK_SPOT_X_M, side * FOOT_Y_M), (2.0, 0.0)))
    done, episode = 0, 2
    while done < primitives:
        placement = random_placement(rng, BABBLE_BALL_RANGE_M, BABBLE_BEARING_RAD)
        report = rig.task("babble", episode, placement, min(per_episode, primitives - done), seed)
        done += report.actions
        episode += 1
    rig.task("save", episode, seed=seed)
    rig.wait(lambda: any(m.model_name == "approach_maps" for m in rig.models), "the approach maps")
    maps = next(m for m in reversed(rig.models) if m.model_name == "approach_maps")
    return int(maps.metrics.get("samples", 0)), time.monotonic() - started


def approach_trial(
    rig: Rig, module: str, placement: Placement, max_primitives: int = 30, index: int = 0
) -> Trial:
    """Trial ``index``: place, request, then judge at the end of every primitive until an end
    (run again from the placement if a restart cuts it).

    The verdict uses the ground truth the sim publishes as each primitive ends; the gate holds
    the next primitive until the verdict is taken.
    """
    episode = lambda: ApproachEpisode(module, placement, max_primitives)  # noqa: E731
    return run_trial(rig, f"{module} trial {index}", module, index, episode)


class ApproachEpisode:
    """The approach's hooks: judged at the end of every primitive, over when in position,
    fallen, stopped by the selector or out of primitives."""

    what = "the selector"

    def __init__(self, module: str, placement: Placement, max_primitives: int) -> None:
        self.trial = Trial(module, placement)
        self.max_primitives = max_primitives
        self.decisions = self.statuses = self.tracks = 0

    def initialise(self, rig: Rig) -> None:
        rig.place(self.trial.placement)

    def before_request(self, rig: Rig) -> None:
        self.decisions, self.statuses, self.tracks = (
            len(rig.decisions),
            len(rig.statuses),
            len(rig.tracks),
        )

    def should_terminate(self, rig: Rig, start: Start) -> bool:
        """The verdict at the end of a primitive: in position, fallen, stopped or out of time."""
        trial = self.trial
        new, stop = rig.decisions[self.decisions :], start.end(rig)
        self.decisions = len(rig.decisions)
        for status in rig.statuses[self.statuses :]:
            trial.primitives += status.primitive in WALKING
            trial.fell |= status.state == "fallen"
        self.statuses = len(rig.statuses)
        trial.fell |= rig.falls > start.falls
        poses = rig.poses
        trial.success, trial.verdict = judge(poses[rig.robot], poses["ball"], poses[PARTNER])
        trial.success &= not trial.fell
        trial.trace += [
            {"chosen": d.chosen, "params": d.params, "values": d.values, "reason": d.reason}
            for d in new
            if d.chosen
        ]
        trial.trace.append({"verdict": trial.verdict, "primitives": trial.primitives})
        if trial.fell:
            trial.ended = "fell"
        elif trial.success:
            trial.ended = "in position"
        elif stop is not None:
            trial.ended = f"selector: {stop.reason}"
        elif trial.primitives >= self.max_primitives:
            trial.ended = f"{self.max_primitives} primitives"
        return bool(trial.ended)

    def judge(self, rig: Rig, start: Start) -> Trial:
        trial = self.trial
        trial.decisions = rig.decisions[start.decisions :]
        trial.ball_track_px = [b for b, _ in rig.tracks[self.tracks :] if b is not None]
        trial.receiver_track_px = [r for _, r in rig.tracks[self.tracks :] if r is not None]
        return trial
