"""The qlearner service: a thin adapter around :class:`SketchAgent` for one mobile robot.

It reads its robot's cues, primitive status, description, the learner's model announcements
and task requests (contract 1); it publishes commands and episode reports; on a ``save`` task
it writes its Q-tables to the model store and announces them. On start it reloads the latest
basis and Q-tables from the store, so a restarted qlearner goes on where it was.
Run: ``visuomotor qlearner --world W --robot R --store-dir D``.
"""

from __future__ import annotations

import logging
from pathlib import Path

from pydantic import Field
from pydantic_settings import SettingsConfigDict

from schemas import keys
from schemas.commands import PrimitiveCommand, PrimitiveStatus, RobotDescription
from schemas.cues import VisionCues
from schemas.learning import ModelAnnouncement
from schemas.tasks import TaskReport, TaskRequest
from services.models.motion_basis import MotionBasis
from services.models.names import BASIS_MODEL
from services.qlearner.agent import TABLES, Output, SketchAgent
from services.qlearner.core import QTable
from services.runtime import BrainSettings, Node, open_node
from services.runtime.model_store import ModelStore
from services.runtime.repeats import Repeats

log = logging.getLogger("visuomotor.qlearner")


class QLearnerSettings(BrainSettings):
    """Settings of the qlearner (env prefix ``VM_QLEARNER_``)."""

    model_config = SettingsConfigDict(env_prefix="VM_QLEARNER_", extra="forbid")

    store_dir: Path = Field(default=Path("models"), description="Root of the model store.")
    replay_sweeps: int = Field(default=60, ge=0, description="Replay sweeps per learning episode.")


def q_model(task: str) -> str:
    """The store's name of a behaviour's Q-table."""
    return f"q_{task}"


class QLearnerService:
    """Binds the agent to the bus and the store."""

    def __init__(self, node: Node, settings: QLearnerSettings, description: RobotDescription):
        world, robot = settings.world, settings.robot
        self.robot = robot
        self.agent = SketchAgent(description, replay_sweeps=settings.replay_sweeps)
        self.store = ModelStore(settings.store_dir)
        self.repeats = Repeats()
        self.cmd = node.publisher(keys.cmd(world, robot), PrimitiveCommand)
        self.report = node.publisher(keys.task_report(world, robot), TaskReport)
        self.models = node.publisher(keys.models(world, robot), ModelAnnouncement)
        self._reload()
        node.subscribe(keys.models(world, robot), ModelAnnouncement, self._on_model)
        node.subscribe(keys.task(world, robot), TaskRequest, self._on_task)
        node.subscribe(keys.primitive_status(world, robot), PrimitiveStatus, self._on_status)
        node.subscribe(keys.cues(world, robot), VisionCues, self._on_cues)
        driver = self.agent.driver
        node.after_error = driver.resumer(lambda: self.agent.request is not None, self.cmd.put)

    def _reload(self) -> None:
        basis = self.store.latest(self.robot, BASIS_MODEL, MotionBasis.from_bytes)
        if basis is not None:
            self.agent.set_basis(basis)
        for task in TABLES:
            table = self.store.latest(self.robot, q_model(task), self._table)
            if table is not None:
                self.agent.tables[task] = table
                log.info("qlearner: reloaded %s", q_model(task))

    def _table(self, payload: bytes) -> QTable:
        """A stored Q-table, refused unless it has this robot's actions."""
        return QTable.from_bytes(payload, actions=len(self.agent.actions))

    def _on_model(self, announcement: ModelAnnouncement) -> None:
        if announcement.model_name == BASIS_MODEL:
            self.agent.set_basis(self.store.read(announcement, MotionBasis.from_bytes))
            log.info("qlearner: basis v%d", announcement.version)

    def _on_task(self, request: TaskRequest) -> None:
        if not self.repeats.fresh(request.task, request.episode, request.attempt):
            return
        self._emit(self.agent.on_task(request))
        if request.task == "save":
            for task in self.agent.tables:
                self._save(task)
            self.report.put(
                TaskReport(
                    robot=self.robot,
                    task="save",
                    episode=request.episode,
                    actions=0,
                    finished=True,
                    reason="saved",
                    attempt=request.attempt,
                )
            )

    def _on_status(self, status: PrimitiveStatus) -> None:
        self._emit(self.agent.on_status(status))

    def _on_cues(self, cues: VisionCues) -> None:
        self._emit(self.agent.on_cues(cues))

    def _emit(self, out: Output) -> None:
        """A learned table is saved before the episode's report goes out, so a qlearner killed
        after it loses nothing (a restart reloads it) and one killed before loses one episode,
        which the experimenter runs again."""
        if out.learned is not None:
            self._save(out.learned)
        if out.command is not None:
            self.cmd.put(out.command)
        if out.report is not None:
            self.report.put(out.report)

    def _save(self, task: str) -> None:
        table = self.agent.tables[task]
        visited = float((table.visits.sum(axis=1) > 0).sum())
        self.models.put(
            self.store.save(
                self.robot, q_model(task), table.to_bytes(), metrics={"states": visited}
            )
        )


def main(settings: QLearnerSettings) -> None:
    """Wait for the description, then behave and learn as task requests say."""
    with open_node("qlearner", settings) as node:
        description = node.robot_description(settings.description_timeout_s)
        QLearnerService(node, settings, description)
        node.spin()
