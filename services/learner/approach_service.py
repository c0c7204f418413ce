"""Binds a humanoid's :class:`ApproachBabbler` to the bus and the model store.

Trained maps go to the store as ``approach_maps`` (torch tensors) and the static flows as
``static_flow`` (npz, read by the vision for self-motion compensation); both are announced on
``models``. At start the newest stored versions are announced again, so a restarted learner
serves exactly what it served before (contract 6).
"""

from __future__ import annotations

import logging
from pathlib import Path

import torch

from schemas import keys
from schemas.commands import PrimitiveCommand, PrimitiveStatus, RobotDescription
from schemas.cues import VisionCues
from schemas.learning import ModelAnnouncement
from schemas.tasks import TaskReport, TaskRequest
from services.learner.babbling import ApproachBabbler, Dataset, Out, Trained
from services.models.approach_maps import ApproachMaps
from services.models.names import MAPS_MODEL, STATIC_FLOW_MODEL
from services.models.static_flow import static_flow_bytes, static_flow_from_bytes
from services.runtime import Node
from services.runtime.model_store import ModelStore
from services.runtime.repeats import Repeats

log = logging.getLogger("visuomotor.learner")


def dataset_path(store_dir: Path, robot: str) -> Path:
    """Where a robot's babbling records are appended, next to its models."""
    return store_dir / robot / "datasets" / "approach.jsonl"


class HumanoidLearnerService:
    """Task requests, statuses and cues in; commands, reports and model announcements out."""

    def __init__(
        self,
        node: Node,
        world: str,
        description: RobotDescription,
        store_dir: Path,
        train_steps: int = 500,
    ) -> None:
        torch.set_num_threads(1)
        robot = description.robot
        self.robot = robot
        self.store = ModelStore(store_dir)
        self.repeats = Repeats()
        dataset = Dataset(dataset_path(store_dir, robot))
        self.core = ApproachBabbler(description, dataset, train_steps=train_steps)
        self.cmd = node.publisher(keys.cmd(world, robot), PrimitiveCommand)
        self.models = node.publisher(keys.models(world, robot), ModelAnnouncement)
        self.report = node.publisher(keys.task_report(world, robot), TaskReport)
        node.subscribe(keys.task(world, robot), TaskRequest, self._on_task)
        node.subscribe(keys.primitive_status(world, robot), PrimitiveStatus, self._on_status)
        node.subscribe(keys.cues(world, robot), VisionCues, self._on_cues)
        driver = self.core.driver
        node.after_error = driver.resumer(lambda: self.core.request is not None, self.cmd.put)
        self.announced: dict[str, ModelAnnouncement] = {}
        validators = {
            STATIC_FLOW_MODEL: static_flow_from_bytes,
            MAPS_MODEL: ApproachMaps.from_bytes,
        }
        for name, validator in validators.items():
            stored = self.store.latest_announcement(robot, name, validator)
            if stored is not None:
                self._announce(stored)

    def _announce(self, announcement: ModelAnnouncement) -> None:
        self.announced[announcement.model_name] = announcement
        self.models.put(announcement)
        log.info("learner: %s v%d", announcement.model_name, announcement.version)

    def _on_task(self, request: TaskRequest) -> None:
        if not self.repeats.fresh(request.task, request.episode, request.attempt):
            return
        self._emit(self.core.on_task(request), request.stamp_s)

    def _on_status(self, status: PrimitiveStatus) -> None:
        self._emit(self.core.on_status(status), status.stamp_s)

    def _on_cues(self, cues: VisionCues) -> None:
        self._emit(self.core.on_cues(cues), cues.stamp_s)

    def _emit(self, outs: list[Out], stamp_s: float) -> None:
        for out in outs:
            if isinstance(out, PrimitiveCommand):
                self.cmd.put(out)
            elif isinstance(out, TaskReport):
                self.report.put(out.model_copy(update={"stamp_s": stamp_s}))
            else:
                self._save(out, stamp_s)

    def _save(self, trained: Trained, stamp_s: float) -> None:
        """Static flow first: the vision compensates before the selector acts on new maps."""
        self._announce(
            self.store.save(
                self.robot,
                STATIC_FLOW_MODEL,
                static_flow_bytes(trained.static_flow_px),
                metrics={"primitives": float(len(trained.static_flow_px))},
                stamp_s=stamp_s,
            )
        )
        self._announce(
            self.store.save(
                self.robot,
                MAPS_MODEL,
                trained.maps.to_bytes(),
                ext="pt",
                metrics=trained.maps.metrics,
                stamp_s=stamp_s,
            )
        )
