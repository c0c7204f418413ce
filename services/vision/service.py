"""The vision service: a thin bus adapter around VisionCore, one process per robot.

It reads only its robot's camera, primitive status and the learner's static-flow announcements
(self-motion compensation, read from the model store), and its description once at start
(contract 1 and 8); it publishes one VisionCues per frame. A bad frame raises in the
core, and the node counts it as a handler error and goes on (contract 3).
Run: ``python -m services.vision --world W --robot R`` (``--help`` lists every setting).
"""

from __future__ import annotations

from pathlib import Path

from pydantic import Field
from pydantic_settings import SettingsConfigDict

from schemas import keys
from schemas.commands import PrimitiveStatus, RobotDescription
from schemas.learning import ModelAnnouncement
from schemas.sensors import CameraImage
from services.models.names import STATIC_FLOW_MODELS
from services.models.static_flow import static_flow_from_bytes
from services.runtime import BrainSettings, Node, open_node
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
    store = ModelStore(settings.store_dir)

    loaded: dict[str, int] = {}
    """The version of each static-flow model in use: one the learner announces again (as it
    does at its start) is not read twice."""

    def on_model(announcement: ModelAnnouncement) -> None:
        name = announcement.model_name
        if name not in STATIC_FLOW_MODELS or announcement.version <= loaded.get(name, 0):
            return
        for primitive, flow in store.read(announcement, static_flow_from_bytes).items():
            core.set_static_flow(primitive, flow)
        loaded[name] = announcement.version

    node.subscribe(keys.models(node.world, node.robot), ModelAnnouncement, on_model)
    for name in STATIC_FLOW_MODELS:  # what the store has already, announced or not
        stored = store.latest_announcement(node.robot, name, static_flow_from_bytes)
        if stored is not None:
            on_model(stored)
    return core


def main(settings: VisionSettings | None = None) -> None:
    """Wait for the robot's description, then process its frames until SIGINT/SIGTERM."""
    settings = settings or VisionSettings()
    with open_node("vision", settings) as node:
        description = node.robot_description(settings.description_timeout_s)
        attach(node, settings, description)
        node.spin()
