"""The learner service: one process per robot, dispatching on the body's kind.

The mobile robot learns the motion-sketch flow basis (stage 1, :mod:`services.learner.mobile`);
a humanoid learns its approach maps (seed 000, :mod:`services.learner.approach_service`).
The learner reads only its robot's cues, primitive status, description and task requests
(contract 1), writes models to the store and announces them on ``models``.
Run: ``visuomotor learner --world W --robot R --store-dir D``.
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
from services.learner.approach_service import HumanoidLearnerService
from services.learner.mobile import WanderLearner
from services.models.motion_basis import MotionBasis
from services.models.names import BASIS_MODEL
from services.runtime import BrainSettings, Node, open_node
from services.runtime.model_store import ModelStore
from services.runtime.repeats import Repeats

log = logging.getLogger("visuomotor.learner")


class LearnerSettings(BrainSettings):
    """Settings of the learner (env prefix ``VM_LEARNER_``)."""

    model_config = SettingsConfigDict(env_prefix="VM_LEARNER_", extra="forbid")

    store_dir: Path = Field(default=Path("models"), description="Root of the model store.")


class MobileLearnerService:
    """Binds a :class:`WanderLearner` to the bus and the store."""

    def __init__(self, node: Node, settings: LearnerSettings, description: RobotDescription):
        world, robot = settings.world, settings.robot
        self.core = WanderLearner(description)
        self.store = ModelStore(settings.store_dir)
        self.repeats = Repeats()
        self.robot = robot
        self.cmd = node.publisher(keys.cmd(world, robot), PrimitiveCommand)
        self.models = node.publisher(keys.models(world, robot), ModelAnnouncement)
        self.report = node.publisher(keys.task_report(world, robot), TaskReport)
        self.episode = self.attempt = 0
        node.subscribe(keys.task(world, robot), TaskRequest, self._on_task)
        node.subscribe(keys.primitive_status(world, robot), PrimitiveStatus, self._on_status)
        node.subscribe(keys.cues(world, robot), VisionCues, self._on_cues)
        driver = self.core.driver
        node.after_error = driver.resumer(lambda: self.core.request is not None, self.cmd.put)
        latest = self.store.latest(robot, BASIS_MODEL, MotionBasis.from_bytes)
        if latest is not None:
            log.info("learner: basis of K=%d in the store", latest.k)

    def _on_task(self, request: TaskRequest) -> None:
        if not self.repeats.fresh(request.task, request.episode, request.attempt):
            return
        self.episode, self.attempt = request.episode, request.attempt
        self._emit(self.core.on_task(request))

    def _on_status(self, status: PrimitiveStatus) -> None:
        self._emit(self.core.on_status(status), status.stamp_s)

    def _on_cues(self, cues: VisionCues) -> None:
        self._emit(self.core.on_cues(cues), cues.stamp_s)

    def _emit(self, out: PrimitiveCommand | MotionBasis | None, stamp_s: float = 0.0) -> None:
        if isinstance(out, PrimitiveCommand):
            self.cmd.put(out)
        elif isinstance(out, MotionBasis):
            metrics = {"K": float(out.k), "E_K_px": float(out.error_px[out.k - 1])}
            announcement = self.store.save(
                self.robot, BASIS_MODEL, out.to_bytes(), metrics=metrics, stamp_s=stamp_s
            )
            self.models.put(announcement)
            self.report.put(
                TaskReport(
                    stamp_s=stamp_s,
                    robot=self.robot,
                    task="wander",
                    episode=self.episode,
                    actions=self.core.done,
                    finished=True,
                    reason=f"basis v{announcement.version} K={out.k}",
                    metrics=metrics,
                    attempt=self.attempt,
                )
            )
            log.info("learner: basis v%d, K=%d", announcement.version, out.k)


def attach(
    node: Node, settings: LearnerSettings, description: RobotDescription
) -> HumanoidLearnerService | MobileLearnerService:
    """The learner the body's kind calls for, bound to the node."""
    if description.body_kind == "humanoid":
        return HumanoidLearnerService(node, settings.world, description, settings.store_dir)
    return MobileLearnerService(node, settings, description)


def main(settings: LearnerSettings) -> None:
    """Wait for the description, then learn what the body's kind calls for."""
    with open_node("learner", settings) as node:
        attach(node, settings, node.robot_description(settings.description_timeout_s))
        node.spin()
