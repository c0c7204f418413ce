"""The selector service: a thin bus adapter around :class:`ApproachSelector`, one per robot.

It reads its robot's module requests, cues, primitive status, description and model
announcements (contract 1); it publishes primitive commands and one logged decision per choice.
The maps come from the model store the learner writes to: the newest stored version at start,
then every announced one.
Run: ``visuomotor selector --world W --robot R --store-dir D``.
"""

from __future__ import annotations

import logging
from pathlib import Path

import torch
from pydantic import Field
from pydantic_settings import SettingsConfigDict

from schemas import keys
from schemas.commands import PrimitiveCommand, PrimitiveStatus, RobotDescription
from schemas.cues import VisionCues
from schemas.learning import ModelAnnouncement, ModuleRequest, SelectorDecision
from services.models.approach_maps import ApproachMaps
from services.models.names import MAPS_MODEL
from services.runtime import BrainSettings, Node, open_node
from services.runtime.model_store import ModelStore
from services.runtime.repeats import Repeats
from services.selector.core import ApproachSelector, Out, SelectorConfig

log = logging.getLogger("visuomotor.selector")


class SelectorSettings(BrainSettings, SelectorConfig):
    """The shared service fields plus the selector core's tuning, from ``VM_SELECTOR_*``."""

    model_config = SettingsConfigDict(env_prefix="VM_SELECTOR_", extra="forbid")

    store_dir: Path = Field(default=Path("models"), description="Root of the model store.")


class SelectorService:
    """Binds a core to a node."""

    def __init__(self, node: Node, settings: SelectorSettings, description: RobotDescription):
        world, robot = settings.world, settings.robot
        self.core = ApproachSelector(
            description, SelectorConfig.model_validate(settings, from_attributes=True)
        )
        self.store = ModelStore(settings.store_dir)
        self.repeats = Repeats()
        self.latest_cues: VisionCues | None = None
        self.maps_version = 0
        self.cmd = node.publisher(keys.cmd(world, robot), PrimitiveCommand)
        self.decision = node.publisher(keys.decision(world, robot), SelectorDecision)
        node.subscribe(keys.module_request(world, robot), ModuleRequest, self._on_request)
        node.subscribe(keys.primitive_status(world, robot), PrimitiveStatus, self._on_status)
        node.subscribe(keys.cues(world, robot), VisionCues, self._on_cues)
        node.subscribe(keys.models(world, robot), ModelAnnouncement, self._on_model)
        driver = self.core.driver
        node.after_error = driver.resumer(lambda: self.core.module is not None, self.cmd.put)
        stored = self.store.latest_announcement(robot, MAPS_MODEL, ApproachMaps.from_bytes)
        if stored is not None:
            self._on_model(stored)

    def _on_model(self, announcement: ModelAnnouncement) -> None:
        if announcement.model_name != MAPS_MODEL or announcement.version <= self.maps_version:
            return
        self.core.set_maps(self.store.read(announcement, ApproachMaps.from_bytes))
        self.maps_version = announcement.version
        log.info("selector: approach maps v%d", announcement.version)

    def _on_request(self, request: ModuleRequest) -> None:
        if not self.repeats.fresh(request.module, request.trial):
            return
        self._emit(self.core.on_request(request, self.latest_cues))

    def _on_status(self, status: PrimitiveStatus) -> None:
        self._emit(self.core.on_status(status))

    def _on_cues(self, cues: VisionCues) -> None:
        if cues.last_of_command:
            self.latest_cues = cues
        self._emit(self.core.on_cues(cues))

    def _emit(self, outs: list[Out]) -> None:
        for out in outs:
            if isinstance(out, PrimitiveCommand):
                self.cmd.put(out)
            else:
                self.decision.put(out)


def main(settings: SelectorSettings) -> None:
    """Wait for the description, then select primitives until SIGINT/SIGTERM."""
    torch.set_num_threads(1)
    with open_node("selector", settings) as node:
        description = node.robot_description(settings.description_timeout_s)
        SelectorService(node, settings, description)
        node.spin()
