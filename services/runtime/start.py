"""How a service process starts: its log lines and its zenoh node."""

from __future__ import annotations

import logging

from rich.logging import RichHandler

from services.runtime import zenoh_config
from services.runtime.node import Node
from services.runtime.settings import ServiceSettings
from services.runtime.zenoh_bus import ZenohBus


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
