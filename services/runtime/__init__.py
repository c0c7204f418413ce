"""What every service shares: a typed Node over a Bus (zenoh or in-memory), settings, start-up.

A brain service's ``main(settings=None)`` is typically::

    with open_node("vision", settings) as node:
        core = VisionCore(...)
        Outbox(node).on(keys.camera, CameraImage, core.on_image)   # what it returns is sent
        node.spin()          # until SIGINT/SIGTERM; then every zenoh entity is undeclared

Tests build ``Node(MemoryBus(broker), ...)`` instead and call ``node.drain()``.

The names below load on first use, so a process that needs one small module of the runtime (a
readiness probe needs only zenoh) does not pay for the rest.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from services.runtime.memory_bus import MemoryBroker, MemoryBus
    from services.runtime.node import Node, Publisher
    from services.runtime.settings import BrainSettings, ServiceSettings
    from services.runtime.start import open_node, setup_logging
    from services.runtime.zenoh_bus import ZenohBus

_HOMES = {
    "BrainSettings": "settings",
    "MemoryBroker": "memory_bus",
    "MemoryBus": "memory_bus",
    "Node": "node",
    "Publisher": "node",
    "ServiceSettings": "settings",
    "ZenohBus": "zenoh_bus",
    "open_node": "start",
    "setup_logging": "start",
}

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


def __getattr__(name: str) -> Any:
    """Import ``name``'s module when the name is first asked for."""
    if name not in _HOMES:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    return getattr(importlib.import_module(f"{__name__}.{_HOMES[name]}"), name)
