"""The selector service: a thin bus adapter around :class:`ApproachSelector`, one per robot.

It reads its robot's module requests, cues, primitive status, description and model
announcements (contract 1); it publishes primitive commands and one logged decision per choice.
Where a behavior state machine asks for the modules (``--follow-behavior``), the selector holds
each command's last frame until the behavior says it has weighed it (``BehaviorSeen``), and a
request that comes while a primitive runs until then: a request takes effect at the end of the
primitive it came in, whatever the bus's timing (contract 4).
The maps come from the model store the learner writes to: the newest stored version at start,
then every announced one.
Run: ``python -m services.selector --world W --robot R --store-dir D``.
"""

from __future__ import annotations

import logging
from collections.abc import Callable
from pathlib import Path

import torch
from pydantic import Field
from pydantic_settings import SettingsConfigDict

from schemas import keys
from schemas.commands import PrimitiveCommand, PrimitiveStatus, RobotDescription
from schemas.cues import VisionCues
from schemas.learning import BehaviorSeen, ModelAnnouncement, ModuleRequest
from services.models.approach_maps import ApproachMaps
from services.models.kick_net import KickNet
from services.models.names import KICK_MODEL, MAPS_MODEL, TRAP_MODEL
from services.models.trap_predictor import TrapPredictor
from services.runtime import BrainSettings, Node, open_node
from services.runtime.model_store import ModelStore
from services.runtime.outbox import Outbox
from services.selector.core import ApproachSelector, SelectorConfig
from services.selector.follow import FollowBehavior
from services.selector.kick import KICK_MODULES, KickConfig, KickSelector
from services.selector.module import ModuleRunner, Out
from services.selector.search import SEARCH_MODULES, SearchSelector
from services.selector.trap import TRAP_MODULES, TrapConfig, TrapSelector

log = logging.getLogger("visuomotor.selector")

#: The learned models the selector acts on, with the validator each is read with.
MODELS: dict[str, Callable[[bytes], ApproachMaps | KickNet | TrapPredictor]] = {
    MAPS_MODEL: ApproachMaps.from_bytes,
    KICK_MODEL: KickNet.from_bytes,
    TRAP_MODEL: TrapPredictor.from_bytes,
}


class SelectorSettings(BrainSettings, SelectorConfig):
    """The shared service fields plus the selector core's tuning, from ``VM_SELECTOR_*``."""

    model_config = SettingsConfigDict(env_prefix="VM_SELECTOR_", extra="forbid")

    store_dir: Path = Field(default=Path("models"), description="Root of the model store.")
    follow_behavior: bool = Field(
        default=False,
        description="Decide at a command's end only once the behavior has weighed its last "
        "frame (the pass graph runs one per robot).",
    )


class SelectorService:
    """Binds a core to a node: requests, statuses and cues in; what the core returns out."""

    def __init__(self, node: Node, settings: SelectorSettings, description: RobotDescription):
        self.core = ApproachSelector(
            description, SelectorConfig.model_validate(settings, from_attributes=True)
        )
        self.kick = KickSelector(description, KickConfig(seed=settings.seed), self.core.driver)
        self.trap = TrapSelector(description, TrapConfig(), self.core.driver)
        self.search = SearchSelector(description, driver=self.core.driver)
        self.others: dict[str, ModuleRunner] = (
            dict.fromkeys(KICK_MODULES, self.kick)
            | dict.fromkeys(TRAP_MODULES, self.trap)
            | dict.fromkeys(SEARCH_MODULES, self.search)
        )
        """The modules beside the approach, each with the core that runs it."""
        self.store = ModelStore(settings.store_dir)
        self.latest_cues: VisionCues | None = None
        self.versions: dict[str, int] = {}
        self.follow = FollowBehavior() if settings.follow_behavior else None
        outbox = Outbox(node)
        outbox.on_request(
            keys.module_request, ModuleRequest, lambda r: (r.module, r.trial), self._on_request
        )
        outbox.on(keys.primitive_status, PrimitiveStatus, self._on_status)
        outbox.on(keys.cues, VisionCues, self._on_cues)
        if self.follow is not None:
            outbox.on(keys.behavior_seen, BehaviorSeen, self._on_seen)
        node.subscribe(keys.models(node.world, node.robot), ModelAnnouncement, self._on_model)
        resend = outbox.publisher(PrimitiveCommand).put
        node.after_error = self.core.driver.resumer(self._busy, resend)
        for name, validator in MODELS.items():
            stored = self.store.latest_announcement(node.robot, name, validator)
            if stored is not None:
                self._on_model(stored)

    def _busy(self) -> bool:
        """A module runs (its last command is resent after a handler error)."""
        return self._running().module is not None

    def _on_model(self, announcement: ModelAnnouncement) -> None:
        name = announcement.model_name
        if name not in MODELS or announcement.version <= self.versions.get(name, 0):
            return
        model = self.store.read(announcement, MODELS[name])
        if isinstance(model, ApproachMaps):
            self.core.set_maps(model)
            self.kick.own_px = self.search.own_px = model.own_px
        elif isinstance(model, KickNet):
            self.kick.set_net(model)
        else:
            self.trap.set_predictor(model)
        self.versions[name] = announcement.version
        log.info("selector: %s v%d", name, announcement.version)

    def _on_request(self, request: ModuleRequest) -> list[Out]:
        """Now, or (following a behavior) at the end of the running primitive."""
        running = self.core.driver.pending is not None
        if self.follow is not None and self.follow.hold(request, running):
            return self._release(self.follow)
        return self._start(request)

    def _start(self, request: ModuleRequest) -> list[Out]:
        """One module at a time: the request goes to the core that runs it; the others stop."""
        target = self.others.get(request.module)
        for other in (self.kick, self.trap, self.search):
            if other is not target:
                other.on_request(request)
        if target is None:
            return self.core.on_request(request, self.latest_cues)
        self.core.on_request(request)
        return list(target.on_request(request))

    def _running(self) -> ApproachSelector | ModuleRunner:
        """The core whose module runs: statuses and cues go to it alone (they share a driver)."""
        runners = (self.kick, self.trap, self.search)
        return next((c for c in runners if c.module is not None), self.core)

    def _on_status(self, status: PrimitiveStatus) -> list[Out]:
        return list(self._running().on_status(status))

    def _on_cues(self, cues: VisionCues) -> list[Out]:
        if cues.last_of_command:
            self.latest_cues = cues
        self.search.seen(cues)
        if self.follow is not None and cues.last_of_command:
            self.follow.frame = cues
            return self._release(self.follow)
        return list(self._running().on_cues(cues))

    def _on_seen(self, seen: BehaviorSeen) -> list[Out]:
        assert self.follow is not None  # subscribed only when following
        self.follow.weighed(seen)
        return self._release(self.follow)

    def _release(self, follow: FollowBehavior) -> list[Out]:
        """The held requests start, then the held frame goes to the running module."""
        released = follow.release()
        if released is None:
            return []
        requests, cues = released
        out = [o for request in requests for o in self._start(request)]
        return out + list(self._running().on_cues(cues))


def main(settings: SelectorSettings | None = None) -> None:
    """Wait for the description, then select primitives until SIGINT/SIGTERM."""
    settings = settings or SelectorSettings()
    torch.set_num_threads(1)
    with open_node("selector", settings) as node:
        description = node.robot_description(settings.description_timeout_s)
        SelectorService(node, settings, description)
        node.spin()
