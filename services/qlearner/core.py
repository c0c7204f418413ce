"""The qlearner's decision loop as a pure core: one decision per finished action.

Task requests pick the behaviour: ``pursue`` (stage 2) and ``track_obstacle`` (stage 3, the
obstacle as the thing to reach) learn or run their own Q-table; ``avoid`` is §4.3's avoidance
from the obstacle-tracking table; ``coordinate`` is stage 4; ``random`` is the baseline. The
reward is what the robot perceives: 1 when the thing pursued fills its view (a touch), plus
our extension, a small reward for perceived progress towards it (:class:`Shaping`).
"""

from __future__ import annotations

import copy

import numpy as np

from schemas.commands import PrimitiveCommand, PrimitiveStatus, RobotDescription
from schemas.cues import VisionCues
from schemas.tasks import TaskReport, TaskRequest
from services.models.motion_basis import MotionBasis
from services.models.names import q_model
from services.models.q_table import QTable
from services.perception.geometry import Floor, pinhole_focal_px
from services.perception.percepts import (
    Percept,
    PerceptConfig,
    obstacle_percept,
    target_percept,
)
from services.qlearner.actions import action_categories, avoidance_action
from services.qlearner.coordination import CoordinationConfig, Coordinator
from services.qlearner.movers import GuardConfig, MoverGuard
from services.qlearner.shaping import Shaping
from services.qlearner.states import Quantiser
from services.runtime.action_driver import ActionDriver, Finished
from services.runtime.outputs import Output, Stored

#: Stage 4's modes, as counted in each episode's report.
MODES = ("pursue", "avoid", "pass", "search", "yield")
#: Q-tables by behaviour, as stored and announced.
TABLES = ("pursue", "track_obstacle")
#: Progress shaping per behaviour, and whether its percept's size is an area (obstacle windows).
SHAPING = {
    "pursue": (Shaping(), False),
    # The obstacle flickers out of view while the robot turns (its flow is then the floor's):
    # a low cap and low costs of losing it keep that from costing much.
    "track_obstacle": (
        Shaping(distance_k=0.35, cap=1.5, lost_cost=0.1),
        True,
    ),
}


class SketchAgent:
    """Stages 2–4 for one mobile robot."""

    def __init__(
        self,
        description: RobotDescription,
        config: PerceptConfig | None = None,
        coordination: CoordinationConfig | None = None,
        replay_sweeps: int = 60,
        guard: GuardConfig | None = None,
        guard_type: type[MoverGuard] = MoverGuard,
    ) -> None:
        """``guard_type`` builds the mover guard from each basis (a benchmark's guard fed the
        sim's truth in place of :class:`MoverGuard`)."""
        self.robot = description.robot
        self.width_px = description.camera.width_px
        self.height_px = description.camera.height_px
        self.period_s = description.camera.period_s
        self.focal_px = pinhole_focal_px(description.camera)
        self.actions = [p.name for p in description.primitives if p.module == "drive"]
        self.config = config or PerceptConfig()
        self.coordination = coordination or CoordinationConfig()
        self.floor = Floor.of(description.camera)
        self.guard_config = guard or GuardConfig()
        self.guard_type = guard_type
        self.guard: MoverGuard | None = None
        self.replay_sweeps = replay_sweeps
        self.tables = {name: QTable(len(self.actions)) for name in TABLES}
        self.basis: MotionBasis | None = None
        self.categories: np.ndarray | None = None
        self.coordinator: Coordinator | None = None
        self.driver = ActionDriver(self.robot)
        self.request: TaskRequest | None = None
        self.target_q = Quantiser.for_target(self.config)
        self.obstacle_q = Quantiser.for_obstacle(self.config)
        self.obstacle: Percept | None = None
        self.rng = np.random.default_rng(0)
        self.previous: tuple[int, int] | None = None
        self.percept_before: Percept | None = None
        self.taken = 0
        self.reward = 0.0
        self.modes = dict.fromkeys(MODES, 0)
        self.learned: str | None = None
        self._before: tuple[int, QTable] | None = None
        """A learning episode's number and its table as it was before the episode."""

    # -- models --------------------------------------------------------------------------------
    def set_basis(self, basis: MotionBasis) -> None:
        """Stage 1's result: expected flows per action and the action categories (Fig. 7b)."""
        order = [basis.actions.index(a) for a in self.actions]
        self.basis = basis
        self.categories = action_categories(basis.coefficients[order, :2])
        self.coordinator = Coordinator.from_basis(
            basis, self.actions, self.coordination, self.focal_px, self.width_px
        )
        if self.floor is not None:
            self.guard = self.guard_type.from_basis(
                self.floor, basis, self.actions, self.period_s, self.guard_config
            )

    # -- events --------------------------------------------------------------------------------
    def on_task(self, request: TaskRequest) -> list[Output]:
        """Start a behaviour; the previous episode ends (its transitions are replayed) and,
        when it had not ended itself, is reported, with its decisions by mode. ``save``
        stores every table."""
        ended = self._finish("ended") if self.request is not None else None
        self.driver.cancel()
        self.request = request if request.task not in ("idle", "save", "wander") else None
        if request.learn and request.task in TABLES:
            self._begin_learning(request)
        learned, self.learned = self.learned, None
        self.rng = np.random.default_rng(request.seed)
        self.target_q.reset()
        self.obstacle_q.reset()
        self.obstacle, self.previous = None, None
        self.taken, self.reward = 0, 0.0
        self.modes = dict.fromkeys(MODES, 0)
        if self.coordinator is not None:
            self.coordinator.reset()
        if self.guard is not None:
            self.guard.reset()
        if request.task == "save":
            return [*self._outputs(learned, None, ended), *self._saved(request)]
        if self.request is None:
            return self._outputs(learned, None, ended)
        first = self.driver.command(self.actions[int(self.rng.integers(len(self.actions)))])
        return self._outputs(learned, first, ended)

    def _outputs(
        self, learned: str | None, command: PrimitiveCommand | None, report: TaskReport | None
    ) -> list[Output]:
        """A learned table is stored before the report goes out, so an agent killed after it
        loses nothing (a restart reloads it) and one killed before loses one episode, which
        the experimenter runs again."""
        outputs: list[Output] = [] if learned is None else [self.stored(learned)]
        return outputs + [o for o in (command, report) if o is not None]

    def stored(self, task: str) -> Stored:
        """``task``'s Q-table as the store keeps it, with how many states it has visited."""
        table = self.tables[task]
        visited = float((table.visits.sum(axis=1) > 0).sum())
        return Stored(q_model(task), table.to_bytes(), metrics={"states": visited})

    def _saved(self, request: TaskRequest) -> list[Output]:
        report = TaskReport(
            robot=self.robot,
            task="save",
            episode=request.episode,
            actions=0,
            finished=True,
            reason="saved",
            attempt=request.attempt,
        )
        return [*(self.stored(task) for task in self.tables), report]

    def _begin_learning(self, request: TaskRequest) -> None:
        """Keep the table as it is before a learning episode; an episode run again (after a
        restart cut it) starts from that table, as its uninterrupted try did (and the store
        gets that table back as its newest)."""
        if self._before is not None and self._before[0] == request.episode:
            self.tables[request.task] = copy.deepcopy(self._before[1])
            self.learned = request.task
        else:
            self._before = (request.episode, copy.deepcopy(self.tables[request.task]))

    def on_status(self, status: PrimitiveStatus) -> list[Output]:
        return self._decide(self.driver.on_status(status))

    def on_cues(self, cues: VisionCues) -> list[Output]:
        return self._decide(self.driver.on_cues(cues))

    # -- deciding ------------------------------------------------------------------------------
    def _perceive(self, finished: Finished, frames: float) -> tuple[Percept | None, Percept | None]:
        """``frames``: the camera frame pairs the finished action ran for."""
        cues = finished.cues
        if cues is None:
            return None, None
        target = target_percept(
            cues, self.width_px, self.height_px, self.config, focal_px=self.focal_px
        )
        if self.basis is not None:
            self.obstacle = obstacle_percept(
                cues,
                self.basis.expected_flow_px(finished.primitive),
                self.width_px,
                self.config,
                self.obstacle,
                frames=frames,
                noise=self.basis.floor_noise(finished.primitive),
            )
        return target, self.obstacle

    def _decide(self, finished: Finished | None) -> list[Output]:
        request = self.request
        if finished is None or request is None:
            return []
        frames = finished.status.duration_s / self.period_s
        target, obstacle = self._perceive(finished, frames)
        last = self.actions.index(finished.primitive)
        states = {
            "pursue": self.tables["pursue"].state(self.target_q.visual_state(target), last),
            "track_obstacle": self.tables["track_obstacle"].state(
                self.obstacle_q.visual_state(obstacle), last
            ),
        }
        self.taken += 1
        if request.task in TABLES:
            percept = target if request.task == "pursue" else obstacle
            touched = percept is not None and percept.touching
            if request.learn:
                table, s = self.tables[request.task], states[request.task]
                shaping, area = SHAPING[request.task]
                if self.previous is not None:
                    progress = shaping.progress(self.percept_before, percept, area)
                    table.learn(*self.previous, float(touched) + progress, s, touched)
                self.percept_before = percept
                if touched:
                    self.reward += 1.0
                    return self._ended("touch")
            action = self.tables[request.task].choose(
                states[request.task], request.epsilon, self.rng, coarse_only=not request.learn
            )
            self.previous = (states[request.task], action)
        elif request.task == "random":
            action = int(self.rng.integers(len(self.actions)))
        elif request.task == "avoid" and self.categories is not None and obstacle is not None:
            track = self.tables["track_obstacle"].values(states["track_obstacle"], True)
            action = avoidance_action(track, self.categories, self.rng)
            self.modes["avoid"] += 1
        else:
            action = self.tables["pursue"].greedy(states["pursue"], self.rng, True)
            mode = "pursue"
            if request.task == "coordinate" and self.coordinator is not None:
                action, mode = self.coordinator.decide(target, obstacle, action, last, frames)
                if self.guard is not None:
                    safe = self.guard.decide(action, last, frames, finished.cues)
                    action, mode = (action, mode) if safe == action else (safe, "yield")
            self.modes[mode] += 1
        if request.max_actions and self.taken >= request.max_actions:
            return self._ended("max_actions")
        return [self.driver.command(self.actions[action])]

    def _ended(self, reason: str) -> list[Output]:
        """The episode ended itself: the table it learned, and its report."""
        report = self._finish(reason)
        learned, self.learned = self.learned, None
        return self._outputs(learned, None, report)

    def _finish(self, reason: str) -> TaskReport:
        request = self.request
        assert request is not None
        self._end_learning()
        self.request = None
        return TaskReport(
            robot=self.robot,
            task=request.task,
            episode=request.episode,
            actions=self.taken,
            reward=self.reward,
            finished=True,
            reason=reason,
            metrics={f"{m}_actions": float(n) for m, n in self.modes.items()},
            attempt=request.attempt,
        )

    def _end_learning(self) -> None:
        """Replay the learning episode's transitions (all recorded ones, newest first)."""
        request = self.request
        if request is not None and request.learn and request.task in TABLES:
            self.tables[request.task].replay(self.replay_sweeps)
            self.learned = request.task
        self.previous = None
