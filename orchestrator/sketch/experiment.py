"""The experimenter's side of the motion sketch: fixtures, task requests, referee metrics.

Only this side reads ground truth (referee poses and events, contract 1): it places the robot
and obstacles between episodes, decides success and collisions, and measures each action's
true yaw rate and forward speed to check stage 1's components. The brains only get task
requests, and the episode ends when the referee says so (or the robot reports its own end).
Every decision is taken at the robot's gate (:mod:`orchestrator.gate`): at the end of a
primitive, with the world standing still, so a seed gives one run over any bus.
"""

from __future__ import annotations

import json
import math
import time
from collections import defaultdict
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from orchestrator.gate import Gate
from orchestrator.restarts import Restarts
from orchestrator.sketch.layout import PARKED
from orchestrator.sketch.sight import REACT_S, Sample, Sight
from schemas import keys
from schemas.commands import PrimitiveStatus, SimFixture
from schemas.referee import BodyPose, RefereeEvent, RefereeState
from schemas.tasks import Task, TaskReport, TaskRequest
from services.runtime import Node
from sim import spec
from sim.world import load_world

SLACK_S = 1e-6
"""Slack on comparisons of sim-time spans: a span of whole actions (10 × 0.3 s) computed from
two stamps lands a rounding error either side of its value, by how long the sim had run
before (a run with restarts starts its episodes later)."""


@dataclass(frozen=True)
class Start:
    """An episode's initial layout."""

    robot_xy_m: tuple[float, float]
    robot_yaw_rad: float
    obstacles: dict[str, tuple[float, float, float, float]] = field(default_factory=dict)
    """name → (x, y, speed, heading); others are parked."""


@dataclass
class Episode:
    """What the referee saw in one episode."""

    task: str
    outcome: str  # touch, collision, timeout, robot_end
    sim_s: float
    actions: int
    collided: bool
    touched: bool
    trajectory_xy_m: list[tuple[float, float]]
    obstacles: dict[str, tuple[float, float, float, float]] = field(default_factory=dict)
    modes: dict[str, float] = field(default_factory=dict)
    collided_with: list[str] = field(default_factory=list)
    """What the robot ran into (or was run into by), first contact first: the referee's names."""
    collision_warning_s: float | None = None
    """How long the first collision's obstacle had been in the camera's view, without a break,
    when it was hit (:mod:`orchestrator.sketch.sight`); None without a collision."""

    @property
    def unseen_collision(self) -> bool:
        """The first collision left no time to turn away: less than ``REACT_S`` in view."""
        return self.collision_warning_s is not None and self.collision_warning_s < REACT_S


class Experimenter:
    """Drives one robot's experiment over the bus; handlers run in this thread via spin."""

    def __init__(
        self,
        node: Node,
        world: str,
        robot: str,
        log: Path | None = None,
        pump: Callable[[], object] | None = None,
    ) -> None:
        """``pump`` runs one round of an in-process graph (which runs this node's handlers
        too); without it the handlers wait on the bus."""
        self.node, self.world, self.robot = node, world, robot
        layout = load_world(world)
        body = next(r.spec for r in layout.robots if r.name == robot)
        self.sight = Sight.of(spec.load(body), layout)
        self._pump = pump or (lambda: node.spin_once(0.02))
        self.log = log
        self.poses: dict[str, BodyPose] = {}
        self.sim_s = 0.0
        self.events: list[RefereeEvent] = []
        self.reports: list[TaskReport] = []
        self.statuses: list[tuple[PrimitiveStatus, BodyPose | None]] = []
        self._fixtures = node.publisher(keys.fixture(world), SimFixture)
        self._tasks = node.publisher(keys.task(world, robot), TaskRequest)
        node.subscribe(keys.referee_state(world), RefereeState, self._on_state)
        node.subscribe(keys.referee_event(world), RefereeEvent, self.events.append)
        node.subscribe(keys.task_report(world, robot), TaskReport, self.reports.append)
        node.subscribe(keys.primitive_status(world, robot), PrimitiveStatus, self._on_status)
        self.gate = Gate(node, self._fixtures, world, robot)
        self.restarts = Restarts(node, world, self._pump)
        self._gated = False
        self.episode_index = 0
        self.seen: list[Sample] | None = None
        """Every ground-truth state while an episode runs (its trajectory and sightings)."""

    # -- handlers ------------------------------------------------------------------------------
    def _on_state(self, state: RefereeState) -> None:
        self.poses = {b.name: b for b in state.bodies}
        self.sim_s = max(self.sim_s, state.stamp_s)
        if self.seen is not None:
            self.seen.append((self.sim_s, self.poses))

    def _on_status(self, status: PrimitiveStatus) -> None:
        self.sim_s = max(self.sim_s, status.stamp_s)
        self.statuses.append((status, self.poses.get(self.robot)))

    def pump(self) -> None:
        """Let the graph work a little (Interrupted when a service went away meanwhile)."""
        self.restarts.pump()

    def spin_until(self, done: Callable[[], bool], wall_timeout_s: float) -> bool:
        """Run handlers until ``done()``; False on the wall-clock timeout (a stuck service)."""
        end = time.monotonic() + wall_timeout_s
        while not done():
            if time.monotonic() > end:
                return False
            self.pump()
        return True

    def _gate(self) -> None:
        """Hold the robot's commands for the experimenter's release (once per run)."""
        if not self._gated:
            self.fixture("gate_robot", self.robot)
            self._gated = True

    # -- fixtures and tasks --------------------------------------------------------------------
    def fixture(self, action: str, target: str = "", **values: float) -> None:
        """Apply a fixture and wait for the sim's ack."""
        seq = self._fixtures.next_seq()
        fixture = SimFixture(seq=seq, action=action, target=target, **values)  # type: ignore[arg-type]
        ack = self.gate.apply(fixture, self.pump)
        if not ack.ok:
            raise RuntimeError(f"fixture {action} refused: {ack.reason}")

    def request(self, task: Task, episode: int | None = None, **fields: object) -> int:
        """Ask the robot for ``task`` in a new episode (or in ``episode`` again); its number."""
        if episode is None:
            self.episode_index += 1
            episode = self.episode_index
        self._tasks.put(
            TaskRequest(
                seq=self._tasks.next_seq(),
                robot=self.robot,
                task=task,
                episode=episode,
                **fields,  # type: ignore[arg-type]
            )
        )
        return episode

    def place(self, start: Start) -> None:
        """The robot first: placing it ends the action it still runs from the episode before,
        so the sim stands still until its first command. Placed last, the sim ticked on
        between the shuttle's placement and the robot's for the rest of that action, and the
        shuttle started its beat up to 0.04 s ahead, by an amount the episode before set."""
        self._gate()
        x, y = start.robot_xy_m
        self.fixture("place_robot", self.robot, x_m=x, y_m=y, yaw_rad=start.robot_yaw_rad)
        for name, xy in PARKED.items():
            x, y, speed, heading = start.obstacles.get(name, (*xy, 0.0, 0.0))
            self.fixture("place_obstacle", name, x_m=x, y_m=y, speed_m_s=speed, heading_rad=heading)

    # -- stage 1 -------------------------------------------------------------------------------
    def wander(
        self, start: Start, actions: int, seed: int, tick: Callable[[int], None]
    ) -> TaskReport:
        """Stage 1 in the learner from ``start``; returns its report once the basis is
        announced (run again from the start if a restart cuts it)."""
        shown = [0]

        def attempt(number: int, tries: list[int]) -> TaskReport:
            tries[0] += 1
            self.place(start)
            self.statuses.clear()
            self.reports.clear()
            ask = lambda: self.request(  # noqa: E731
                "wander", number, max_actions=actions, seed=seed, attempt=tries[0]
            )
            ask()
            done = lambda: any(  # noqa: E731
                r.task == "wander" and r.finished and r.attempt == tries[0] for r in self.reports
            )

            def progress() -> bool:
                count = sum(1 for s, _ in self.statuses if s.state == "done")
                if count > shown[0]:
                    tick(count - shown[0])
                    shown[0] = count
                return done()

            self.gate.run(self.pump, progress, done, 600.0, "stage 1", ask)
            return next(r for r in self.reports if r.task == "wander" and r.attempt == tries[0])

        self.episode_index += 1
        number, tries = self.episode_index, [-1]
        return self.restarts.run("stage 1", lambda: attempt(number, tries))

    def true_motion(self) -> dict[str, tuple[float, float]]:
        """Per primitive, the mean true (yaw rate rad/s, forward speed m/s) while it ran."""
        sums: dict[str, list[tuple[float, float]]] = defaultdict(list)
        started: dict[int, BodyPose] = {}
        for status, pose in self.statuses:
            if pose is None:
                continue
            if status.state == "running":
                started[status.command_seq] = pose
            elif status.state == "done" and status.command_seq in started:
                before = started.pop(status.command_seq)
                duration = max(status.duration_s, 1e-6)
                dyaw = math.remainder(pose.yaw_rad - before.yaw_rad, math.tau)
                heading = before.yaw_rad + dyaw / 2.0
                forward = (pose.x_m - before.x_m) * math.cos(heading) + (
                    pose.y_m - before.y_m
                ) * math.sin(heading)
                sums[status.primitive].append((dyaw / duration, forward / duration))
        return {name: tuple(np.mean(v, axis=0)) for name, v in sums.items()}  # type: ignore[misc]

    # -- episodes ------------------------------------------------------------------------------
    def episode(
        self,
        task: Task,
        start: Start,
        max_sim_s: float,
        learn: bool = False,
        epsilon: float = 0.0,
        seed: int = 0,
        stop_on_collision: bool = True,
    ) -> Episode:
        """One episode from ``start``; ends at touch, collision, robot's own end or timeout
        (run again from the start if a restart cuts it)."""
        self.episode_index += 1
        number, tries = self.episode_index, [-1]

        def attempt() -> Episode:
            tries[0] += 1
            return self._episode(
                task, start, max_sim_s, learn, epsilon, seed, stop_on_collision, number, tries[0]
            )

        episode = self.restarts.run(f"episode {number}", attempt)
        if self.log is not None:
            with self.log.open("a") as handle:
                summary = {k: v for k, v in asdict(episode).items() if k != "trajectory_xy_m"}
                handle.write(json.dumps(summary) + "\n")
        return episode

    def _episode(
        self,
        task: Task,
        start: Start,
        max_sim_s: float,
        learn: bool,
        epsilon: float,
        seed: int,
        stop_on_collision: bool,
        number: int,
        attempt: int,
    ) -> Episode:
        """One try of episode ``number``."""
        self.place(start)
        self.events.clear()
        self.reports.clear()
        self.statuses.clear()
        t0 = self.sim_s
        seen: list[Sample] = []
        self.seen = seen
        ask = lambda: self.request(  # noqa: E731
            task, number, learn=learn, epsilon=epsilon, seed=seed, attempt=attempt
        )
        ask()
        wanted = "collision" if task == "track_obstacle" else "target_touch"
        outcome = ["timeout"]
        touched_at = [math.inf]
        mine = lambda: [  # noqa: E731
            r for r in self.reports if r.finished and r.episode == number and r.attempt == attempt
        ]
        ended = lambda: bool(mine())  # noqa: E731

        def over() -> bool:
            mine = [e for e in self.events if e.robot == self.robot]
            if any(e.kind == wanted for e in mine):
                # A learner must see the touch itself (its reward is what it perceives): give
                # it the rest of the action and one more before the episode is called.
                touched_at[0] = min(touched_at[0], self.sim_s)
                outcome[0] = "touch"
                return not learn or ended() or self.sim_s - touched_at[0] > 0.7 + SLACK_S
            elif stop_on_collision and any(e.kind == "collision" for e in mine):
                outcome[0] = "collision"
            elif ended():
                outcome[0] = "robot_end"
            elif self.sim_s - t0 >= max_sim_s - SLACK_S:
                outcome[0] = "timeout"
            else:
                return False
            return True

        self.gate.run(self.pump, over, ended, 300.0, f"the episode of {task}", ask)
        self.seen = None
        trajectory = [(p.x_m, p.y_m) for _, poses in seen if (p := poses.get(self.robot))]
        trajectory = [xy for i, xy in enumerate(trajectory) if i == 0 or xy != trajectory[i - 1]]
        self.request("idle")
        # The robot reports an episode the idle request ended (its decisions by mode).
        if not self.spin_until(lambda: bool(mine()), 300.0):
            raise TimeoutError(f"the robot did not report episode {number}")
        kinds = {e.kind for e in self.events if e.robot == self.robot}
        contacts = [e for e in self.events if e.robot == self.robot and e.kind == "collision"]
        hits = [e.detail for e in contacts]
        report = next(iter(mine()), None)
        return Episode(
            task=task,
            outcome=outcome[0],
            sim_s=round(self.sim_s - t0, 6),  # sim stamps carry float rounding
            actions=sum(1 for s, _ in self.statuses if s.state == "done"),
            collided="collision" in kinds,
            touched="target_touch" in kinds,
            trajectory_xy_m=trajectory,
            obstacles=dict(start.obstacles),
            modes=dict(report.metrics) if report else {},
            collided_with=list(dict.fromkeys(hits)),
            collision_warning_s=(
                self.sight.warning_s(seen, self.robot, contacts[0].detail, contacts[0].stamp_s)
                if contacts
                else None
            ),
        )

    def save_models(self) -> None:
        """Ask the qlearner to store its Q-tables; wait for its report."""

        def save() -> None:
            self.reports.clear()
            self.request("save")
            if not self.spin_until(lambda: any(r.task == "save" for r in self.reports), 300.0):
                raise TimeoutError("the qlearner did not save")

        self.restarts.run("saving the Q-tables", save)
