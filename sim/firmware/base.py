"""The contract between the sim's lockstep loop and a body's firmware.

The sim owns time: every control tick it calls ``tick`` on the firmware of each robot with a
running primitive, then steps physics. Firmware only reads its own body's sensors and writes
joint (or wheel) targets within the spec's torque and speed limits; it never moves a body by
hand (no teleport, no base constraint). Firmware is chosen by the spec's ``controller`` name
through the registry in ``sim.firmware``.
"""

from __future__ import annotations

from typing import Protocol

from schemas.commands import PrimitiveSpec


class Firmware(Protocol):
    """Runs one primitive at a time to completion, one control tick per call."""

    def primitives(self) -> list[PrimitiveSpec]:
        """Every primitive this body offers, with parameter ranges and meanings."""
        ...

    def start(self, primitive: str, params: dict[str, float]) -> None:
        """Begin a primitive whose name and parameters the sim has already checked."""
        ...

    def tick(self, dt_s: float) -> bool:
        """Advance the running primitive by one control period; True once it has finished."""
        ...

    def stop(self) -> None:
        """Abandon the running primitive and hold a safe posture (stand, or wheels stopped)."""
        ...

    def fallen(self) -> bool:
        """True when the body has fallen (torso tilt past the spec's limit)."""
        ...
