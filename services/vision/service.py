"""The vision service: a thin bus adapter around VisionCore, one process per robot.

It reads only its robot's camera, primitive status and the learner's static-flow announcements
(self-motion compensation, read from the model store), and its description once at start
(contract 1 and 8); it publishes one VisionCues per frame. A bad frame raises in the
core, and the node counts it as a handler error and goes on (contract 3).
Run: ``python -m services.vision --world W --robot R`` (``--help`` lists every setting).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from pydantic import Field
from pydantic_settings import SettingsConfigDict

from schemas import keys
from schemas.commands import PrimitiveStatus, RobotDescription
from schemas.sensors import CameraImage
from services.models.names import STATIC_FLOW_MODELS
from services.models.static_flow import static_flow_from_bytes
from services.runtime import BrainSettings, Node, open_node
from services.runtime.model_follow import follow_models
from services.runtime.model_store import ModelStore
from services.runtime.outbox import Outbox
from services.vision.core import VisionConfig, VisionCore


class VisionSettings(BrainSettings, VisionConfig):
    """The shared service fields plus the vision core's tuning, from ``VM_VISION_*``."""

    model_config = SettingsConfigDict(env_prefix="VM_VISION_", extra="forbid")

    store_dir: Path = Field(
        default=Path("models"), description="Model store the learner announces static flows in."
    )


def attach(node: Node, settings: VisionSettings, description: RobotDescription) -> VisionCore:
    """Wire a core for ``description`` to the node: camera and status in, cues out."""
    core = VisionCore(description, VisionConfig.model_validate(settings, from_attributes=True))
    outbox = Outbox(node)
    outbox.on(keys.camera, CameraImage, core.on_image)
    node.subscribe(keys.primitive_status(node.world, node.robot), PrimitiveStatus, core.on_status)

    def use(_name: str, flows: dict[str, np.ndarray]) -> None:
        for primitive, flow in flows.items():
            core.set_static_flow(primitive, flow)

    codecs = dict.fromkeys(STATIC_FLOW_MODELS, static_flow_from_bytes)
    follow_models(node, ModelStore(settings.store_dir), codecs, use)
    return core


def main(settings: VisionSettings | None = None) -> None:
    """Wait for the robot's description, then process its frames until SIGINT/SIGTERM."""
    settings = settings or VisionSettings()
    with open_node("vision", settings) as node:
        description = node.robot_description(settings.description_timeout_s)
        attach(node, settings, description)
        node.spin()
