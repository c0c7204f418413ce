"""Body firmware by controller name (Gymnasium-style ``register(name, "module:Class")``).

A spec's ``[controller] name`` picks the firmware here; a new body registers its controller
with one line below (or by calling :func:`register` before the sim starts). A firmware class
is built as ``Class(body, spec)`` and must satisfy :class:`sim.firmware.base.Firmware`.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING

from sim.spec import SpecError

if TYPE_CHECKING:
    from sim.body import Body
    from sim.firmware.base import Firmware
    from sim.spec import RobotSpec

_REGISTRY: dict[str, str] = {}


def register(name: str, entry_point: str) -> None:
    """Make controller ``name`` build ``entry_point`` (``"package.module:Class"``)."""
    if ":" not in entry_point:
        raise ValueError(f"entry point {entry_point!r} must look like 'package.module:Class'")
    _REGISTRY[name] = entry_point


def registered() -> list[str]:
    """Every controller name known, sorted."""
    return sorted(_REGISTRY)


def make(body: Body, spec: RobotSpec) -> Firmware:
    """Build the firmware the spec names for a loaded body."""
    name = spec.controller.name
    if name not in _REGISTRY:
        raise SpecError(f"{spec.name}: unknown controller {name!r} (known: {registered()})")
    module_name, class_name = _REGISTRY[name].split(":")
    cls = getattr(importlib.import_module(module_name), class_name)
    firmware: Firmware = cls(body, spec)
    return firmware


register("wheels", "sim.firmware.wheels:Wheels")
register("humanoid", "sim.firmware.humanoid.firmware:Humanoid")
