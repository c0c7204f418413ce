"""What every service shares: a typed Node over a Bus (zenoh or in-memory), settings, start-up.

A service's ``main(settings)`` is typically::

    with open_node("vision", settings) as node:
        core = VisionCore(...)
        cues = node.publisher(keys.cues(settings.world, settings.robot), VisionCues)
        node.subscribe(keys.camera(settings.world, settings.robot), CameraImage,
                       lambda image: cues.put(core.on_image(image)))
        node.spin()          # until SIGINT/SIGTERM; then every zenoh entity is undeclared

Tests build ``Node(MemoryBus(broker), ...)`` instead and call ``node.drain()``.
"""

from __future__ import annotations

import logging

from rich.logging import RichHandler

from services.runtime import zenoh_config
from services.runtime.memory_bus import MemoryBroker, MemoryBus
from services.runtime.node import Node, Publisher
from services.runtime.settings import BrainSettings, ServiceSettings
from services.runtime.zenoh_bus import ZenohBus

__all__ = [
    "BrainSettings",
    "MemoryBroker",
    "MemoryBus",
    "Node",
    "Publisher",
    "ServiceSettings",
    "ZenohBus",
    "open_node",
    "setup_logging",
]


def setup_logging(level: str = "INFO") -> None:
    """Plain, timestamp-free log lines (the launcher prefixes them with the process name)."""
    logging.basicConfig(
        level=level.upper(),
        format="%(message)s",
        handlers=[RichHandler(show_time=False, show_path=False, markup=False)],
        force=True,
    )


def open_node(service: str, settings: ServiceSettings) -> Node:
    """Open the zenoh session the settings name, announce the service, stop on SIGINT/SIGTERM."""
    setup_logging(settings.log_level)
    node = Node(
        ZenohBus(zenoh_config.load(settings.zenoh_config)), service, settings.robot, settings.world
    )
    node.install_signal_handlers()
    return node
