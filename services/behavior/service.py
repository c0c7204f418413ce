"""The behavior service: a thin bus adapter around :class:`PassBehavior`, one per robot.

It reads its robot's task requests (``pass`` starts the state machine, any other stops it), the
selector's logged decisions and its own cues (contract 1), and publishes module requests and
its state on every transition. Run: ``python -m services.behavior --world W --robot R``.
"""

from __future__ import annotations

from pydantic_settings import SettingsConfigDict

from schemas import keys
from schemas.cues import VisionCues
from schemas.learning import SelectorDecision
from schemas.tasks import TaskRequest
from services.behavior.core import BehaviorConfig, Out, PassBehavior
from services.runtime import BrainSettings, Node, open_node
from services.runtime.outbox import Outbox, task_identity


class BehaviorSettings(BrainSettings, BehaviorConfig):
    """The shared service fields plus the state machine's choices, from ``VM_BEHAVIOR_*``."""

    model_config = SettingsConfigDict(env_prefix="VM_BEHAVIOR_", extra="forbid")


def attach(node: Node, settings: BehaviorSettings, height_px: int) -> PassBehavior:
    """Wire a state machine for the node's robot: tasks, decisions and cues in."""
    config = BehaviorConfig.model_validate(settings, from_attributes=True)
    core = PassBehavior(node.robot, height_px, config)
    outbox = Outbox(node)

    def on_task(request: TaskRequest) -> list[Out]:
        if request.robot != node.robot:
            return []
        return core.start(request.stamp_s) if request.task == "pass" else core.stop()

    outbox.on_request(keys.task, TaskRequest, task_identity, on_task)
    outbox.on(keys.decision, SelectorDecision, lambda d: core.on_decision(d, d.stamp_s))
    outbox.on(keys.cues, VisionCues, core.on_cues)
    return core


def main(settings: BehaviorSettings | None = None) -> None:
    """Wait for the robot's description, then run its state machine until SIGINT/SIGTERM."""
    settings = settings or BehaviorSettings()
    with open_node("behavior", settings) as node:
        description = node.robot_description(settings.description_timeout_s)
        attach(node, settings, description.camera.height_px)
        node.spin()
