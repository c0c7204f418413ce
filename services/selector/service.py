"""The selector service: a thin bus adapter around :class:`ApproachSelector`, one per robot.

It reads its robot's module requests, cues, primitive status, description and model
announcements (contract 1); it publishes primitive commands and one logged decision per choice.
The maps come from the model store the learner writes to: the newest stored version at start,
then every announced one.
Run: ``python -m services.selector --world W --robot R --store-dir D``.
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
from schemas.learning import ModelAnnouncement, ModuleRequest
from services.models.approach_maps import ApproachMaps
from services.models.names import MAPS_MODEL
from services.runtime import BrainSettings, Node, open_node
from services.runtime.model_store import ModelStore
from services.runtime.outbox import Outbox
from services.selector.core import ApproachSelector, Out, SelectorConfig

log = logging.getLogger("visuomotor.selector")


class SelectorSettings(BrainSettings, SelectorConfig):
    """The shared service fields plus the selector core's tuning, from ``VM_SELECTOR_*``."""

    model_config = SettingsConfigDict(env_prefix="VM_SELECTOR_", extra="forbid")

    store_dir: Path = Field(default=Path("models"), description="Root of the model store.")


class SelectorService:
    """Binds a core to a node: requests, statuses and cues in; what the core returns out."""

    def __init__(self, node: Node, settings: SelectorSettings, description: RobotDescription):
        self.core = ApproachSelector(
            description, SelectorConfig.model_validate(settings, from_attributes=True)
        )
        self.store = ModelStore(settings.store_dir)
        self.latest_cues: VisionCues | None = None
        self.maps_version = 0
        outbox = Outbox(node)
        outbox.on_request(
            keys.module_request, ModuleRequest, lambda r: (r.module, r.trial), self._on_request
        )
        outbox.on(keys.primitive_status, PrimitiveStatus, self.core.on_status)
        outbox.on(keys.cues, VisionCues, self._on_cues)
        node.subscribe(keys.models(node.world, node.robot), ModelAnnouncement, self._on_model)
        resend = outbox.publisher(PrimitiveCommand).put
        node.after_error = self.core.driver.resumer(lambda: self.core.module is not None, resend)
        stored = self.store.latest_announcement(node.robot, MAPS_MODEL, ApproachMaps.from_bytes)
        if stored is not None:
            self._on_model(stored)

    def _on_model(self, announcement: ModelAnnouncement) -> None:
        if announcement.model_name != MAPS_MODEL or announcement.version <= self.maps_version:
            return
        self.core.set_maps(self.store.read(announcement, ApproachMaps.from_bytes))
        self.maps_version = announcement.version
        log.info("selector: approach maps v%d", announcement.version)

    def _on_request(self, request: ModuleRequest) -> list[Out]:
        return self.core.on_request(request, self.latest_cues)

    def _on_cues(self, cues: VisionCues) -> list[Out]:
        if cues.last_of_command:
            self.latest_cues = cues
        return self.core.on_cues(cues)


def main(settings: SelectorSettings | None = None) -> None:
    """Wait for the description, then select primitives until SIGINT/SIGTERM."""
    settings = settings or SelectorSettings()
    torch.set_num_threads(1)
    with open_node("selector", settings) as node:
        description = node.robot_description(settings.description_timeout_s)
        SelectorService(node, settings, description)
        node.spin()
