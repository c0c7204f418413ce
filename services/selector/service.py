"""The selector service: a thin bus adapter around the registered module runners
(:data:`services.selector.runners.RUNNERS`), one process per robot.

It reads its robot's module requests, cues, primitive status, description and model
announcements (contract 1); it publishes primitive commands and one logged decision per choice.
Where a behavior state machine asks for the modules (``--follow-behavior``), the selector holds
each command's last frame until the behavior says it has weighed it (``BehaviorSeen``), and a
request that comes while a primitive runs until then: a request takes effect at the end of the
primitive it came in, whatever the bus's timing (contract 4).
The models each runner follows come from the model store the learner writes to: the newest
stored version at start, then every announced one. Each runner's settings are a section of the
service's (``--kick.look-s 0.3``).
Run: ``python -m services.selector --world W --robot R --store-dir D``.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import torch
from pydantic import Field, create_model
from pydantic_settings import SettingsConfigDict

from schemas import keys
from schemas.commands import PrimitiveCommand, PrimitiveStatus, RobotDescription
from schemas.cues import VisionCues
from schemas.learning import BehaviorSeen, ModuleRequest
from services.runtime import BrainSettings, Node, open_node
from services.runtime.action_driver import ActionDriver
from services.runtime.model_follow import follow_models
from services.runtime.model_store import ModelStore
from services.runtime.outbox import Outbox
from services.selector.follow import FollowBehavior
from services.selector.module import ModuleRunner, Out
from services.selector.runners import RUNNERS, followed_models


class SelectorFields(BrainSettings):
    """The shared service fields and the selector's own, from ``VM_SELECTOR_*``."""

    model_config = SettingsConfigDict(
        env_prefix="VM_SELECTOR_", extra="forbid", env_nested_delimiter="__"
    )

    store_dir: Path = Field(default=Path("models"), description="Root of the model store.")
    follow_behavior: bool = Field(
        default=False,
        description="Decide at a command's end only once the behavior has weighed its last "
        "frame (the pass graph runs one per robot).",
    )
    seed: int = Field(default=0, ge=0, description="Seeds what the modules draw, with the trial.")


_SECTIONS: dict[str, Any] = {
    runner.section: (
        runner.settings,
        Field(default_factory=runner.settings, description=runner.settings.__doc__),
    )
    for runner in RUNNERS
}
SelectorSettings = create_model(
    "SelectorSettings",
    __base__=SelectorFields,
    __doc__="The selector's fields plus one section per module runner (``--kick.look-s``, "
    "``VM_SELECTOR_KICK__LOOK_S``).",
    __module__=__name__,
    **_SECTIONS,
)


class SelectorService:
    """Binds the registered runners to a node: requests, statuses and cues in; what the running
    module returns out."""

    def __init__(self, node: Node, settings: SelectorFields, description: RobotDescription):
        self.driver = ActionDriver(description.robot)
        """One driver for every runner, so command numbers never repeat."""
        self.runners: list[ModuleRunner[Any]] = [
            runner(description, getattr(settings, runner.section), self.driver, settings.seed)
            for runner in RUNNERS
        ]
        self.by_module = {module: runner for runner in self.runners for module in runner.modules}
        self.latest_cues: VisionCues | None = None
        self.follow = FollowBehavior() if settings.follow_behavior else None
        outbox = Outbox(node)
        outbox.on_request(
            keys.module_request, ModuleRequest, lambda r: (r.module, r.trial), self._on_request
        )
        outbox.on(keys.primitive_status, PrimitiveStatus, self._on_status)
        outbox.on(keys.cues, VisionCues, self._on_cues)
        if self.follow is not None:
            outbox.on(keys.behavior_seen, BehaviorSeen, self._on_seen)
        resend = outbox.publisher(PrimitiveCommand).put
        node.after_error = self.driver.resumer(self._busy, resend)
        follow_models(node, ModelStore(settings.store_dir), followed_models(), self._on_model)

    def _busy(self) -> bool:
        """A module runs (its last command is resent after a handler error)."""
        return self._running().module is not None

    def _on_model(self, name: str, model: Any) -> None:
        for runner in self.runners:
            if name in runner.follows:
                runner.set_model(name, model)

    def _on_request(self, request: ModuleRequest) -> list[Out]:
        """Now, or (following a behavior) at the end of the running primitive."""
        running = self.driver.pending is not None
        if self.follow is not None and self.follow.hold(request, running):
            return self._release(self.follow)
        return self._start(request)

    def _start(self, request: ModuleRequest) -> list[Out]:
        """One module at a time: the other runners stop, then the module's own starts."""
        target = self.by_module.get(request.module)
        for runner in self.runners:
            if runner is not target:
                runner.on_request(request)
        return [] if target is None else list(target.on_request(request, self.latest_cues))

    def _running(self) -> ModuleRunner[Any]:
        """The runner whose module runs: statuses and cues go to it alone (they share a driver)."""
        return next((r for r in self.runners if r.module is not None), self.runners[0])

    def _on_status(self, status: PrimitiveStatus) -> list[Out]:
        return list(self._running().on_status(status))

    def _on_cues(self, cues: VisionCues) -> list[Out]:
        if cues.last_of_command:
            self.latest_cues = cues
        for runner in self.runners:
            runner.seen(cues)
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


def main(settings: SelectorFields | None = None) -> None:
    """Wait for the description, then select primitives until SIGINT/SIGTERM."""
    settings = settings or SelectorSettings()
    torch.set_num_threads(1)
    with open_node("selector", settings) as node:
        description = node.robot_description(settings.description_timeout_s)
        SelectorService(node, settings, description)
        node.spin()
