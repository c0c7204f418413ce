"""The learner service: one process per robot, dispatching on the body's kind.

The mobile robot learns the motion-sketch flow basis (stage 1, :mod:`services.learner.mobile`);
a humanoid learns its approach maps (the pass paper, :mod:`services.learner.approach_service`).
The learner reads only its robot's cues, primitive status, description and task requests
(contract 1), writes models to the store and announces them on ``models``.
Run: ``python -m services.learner --world W --robot R --store-dir D``.
"""

from __future__ import annotations

import logging
from pathlib import Path

from pydantic import Field
from pydantic_settings import SettingsConfigDict

from schemas.commands import RobotDescription
from services.learner.mobile import WanderLearner
from services.models.motion_basis import MotionBasis
from services.models.names import BASIS_MODEL
from services.runtime import BrainSettings, Node, open_node
from services.runtime.outbox import Outbox, TaskCore

log = logging.getLogger("visuomotor.learner")


class LearnerSettings(BrainSettings):
    """Settings of the learner (env prefix ``VM_LEARNER_``)."""

    model_config = SettingsConfigDict(env_prefix="VM_LEARNER_", extra="forbid")

    store_dir: Path = Field(default=Path("models"), description="Root of the model store.")


def attach(node: Node, settings: LearnerSettings, description: RobotDescription) -> TaskCore:
    """The learner the body's kind calls for, bound to the node."""
    outbox = Outbox(node, settings.store_dir)
    if description.body_kind == "humanoid":  # torch loads only for a humanoid's learner
        from services.learner.approach_service import attach_humanoid

        return attach_humanoid(outbox, description, settings.store_dir)
    core = WanderLearner(description)
    outbox.run_tasks(core)
    assert outbox.store is not None
    latest = outbox.store.latest(node.robot, BASIS_MODEL, MotionBasis.from_bytes)
    if latest is not None:
        log.info("learner: basis of K=%d in the store", latest.k)
    return core


def main(settings: LearnerSettings | None = None) -> None:
    """Wait for the description, then learn what the body's kind calls for."""
    settings = settings or LearnerSettings()
    with open_node("learner", settings) as node:
        attach(node, settings, node.robot_description(settings.description_timeout_s))
        node.spin()
