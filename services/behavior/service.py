"""The behavior service: a thin bus adapter around :class:`PassBehavior`, one per robot.

It reads its robot's task requests (``pass`` starts the state machine, any other stops it), the
selector's logged decisions, its own cues and approach maps (contract 1), and its partner's
team talk, the one message of the partner a brain reads; it publishes module requests, its
state on every transition, and its own team talk on every frame. A frame whose judgement of
who goes needs a word the partner has not said yet waits for it (:class:`TeamHold`).
Run: ``python -m services.behavior --world W --robot R --partner P --store-dir D``.
"""

from __future__ import annotations

import logging
import time
from collections import deque
from collections.abc import Callable, Iterable
from pathlib import Path

import torch
from pydantic import Field
from pydantic_settings import SettingsConfigDict

from schemas import keys
from schemas.cues import VisionCues
from schemas.learning import SelectorDecision, TeamMessage
from schemas.tasks import TaskRequest
from services.behavior.core import BehaviorConfig, Out, PassBehavior
from services.models.approach_maps import ApproachMaps
from services.models.names import MAPS_MODEL
from services.runtime import BrainSettings, Node, open_node
from services.runtime.model_follow import follow_models
from services.runtime.model_store import ModelStore
from services.runtime.outbox import Outbox, task_identity

log = logging.getLogger("visuomotor.behavior")


class BehaviorSettings(BrainSettings, BehaviorConfig):
    """The shared service fields plus the state machine's choices, from ``VM_BEHAVIOR_*``."""

    model_config = SettingsConfigDict(env_prefix="VM_BEHAVIOR_", extra="forbid")

    store_dir: Path = Field(default=Path("models"), description="Root of the model store.")
    team_wait_s: float = Field(
        default=10.0,
        gt=0.0,
        description="Wall seconds a frame waits for the partner's word before the partner is "
        "taken as silent (judged alone until it speaks again).",
    )


class TeamHold:
    """The robot's frames, in order, each weighed once the team talk lets the core judge it."""

    def __init__(
        self,
        core: PassBehavior,
        send: Callable[[Iterable[Out]], None],
        wait_s: float,
        clock: Callable[[], float] = time.monotonic,
    ) -> None:
        self.core, self.send, self.wait_s, self.clock = core, send, wait_s, clock
        self.held: deque[VisionCues] = deque()
        self.since_s: float | None = None
        """When the first held frame began to wait (wall clock)."""

    def on_cues(self, cues: VisionCues) -> None:
        self.held.append(cues)
        self.release()

    def on_team(self, message: TeamMessage) -> None:
        self.core.on_team(message)
        self.release()

    def release(self) -> None:
        """Weigh every held frame that may be weighed; a wait past ``wait_s`` goes on alone."""
        while self.held:
            if not self.core.ready(self.held[0]):
                now = self.clock()
                self.since_s = now if self.since_s is None else self.since_s
                if now - self.since_s < self.wait_s:
                    return
                log.warning(
                    "%s: no word from %s: judged alone", self.core.robot, self.core.team.partner
                )
                self.core.team.deaf = True
            self.since_s = None
            self.send(self.core.on_cues(self.held.popleft()))


def attach(node: Node, settings: BehaviorSettings, height_px: int) -> TeamHold:
    """Wire a state machine for the node's robot: tasks, decisions, cues, maps and the
    partner's word in."""
    config = BehaviorConfig.model_validate(settings, from_attributes=True)
    core = PassBehavior(node.robot, height_px, config)
    outbox = Outbox(node)
    hold = TeamHold(core, outbox.send, settings.team_wait_s, node.clock)

    def on_task(request: TaskRequest) -> list[Out]:
        if request.robot != node.robot:
            return []
        return core.start(request.stamp_s) if request.task == "pass" else core.stop()

    outbox.on_request(keys.task, TaskRequest, task_identity, on_task)
    outbox.on(keys.decision, SelectorDecision, lambda d: core.on_decision(d, d.stamp_s))
    node.subscribe(keys.cues(node.world, node.robot), VisionCues, hold.on_cues)
    if config.partner:
        node.subscribe(keys.team(node.world, config.partner), TeamMessage, hold.on_team)
    maps = {MAPS_MODEL: ApproachMaps.from_bytes}
    follow_models(node, ModelStore(settings.store_dir), maps, lambda _, m: core.set_maps(m))
    return hold


def main(settings: BehaviorSettings | None = None) -> None:
    """Wait for the robot's description, then run its state machine until SIGINT/SIGTERM."""
    settings = settings or BehaviorSettings()
    torch.set_num_threads(1)
    with open_node("behavior", settings) as node:
        description = node.robot_description(settings.description_timeout_s)
        hold = attach(node, settings, description.camera.height_px)
        node.spin(idle=hold.release)
