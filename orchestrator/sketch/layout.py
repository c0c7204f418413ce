"""The sketch world's layout as the experimenter uses it, read from its world file
(``sim/worlds/sketch.toml``), so starts, parking spots and figures follow what the sim builds."""

from __future__ import annotations

from orchestrator.sketch.processes import WORLD
from sim.world import ObstacleSpec, TargetSpec, load_world

SPEC = load_world(WORLD)


def _obstacle(name: str) -> ObstacleSpec:
    return next(o for o in SPEC.obstacles if o.name == name)


def _target() -> TargetSpec:
    if SPEC.target is None:
        raise ValueError(f"world {WORLD} has no target")
    return SPEC.target


TARGET = _target()
TARGET_XY_M = TARGET.xy_m
BOX, SHUTTLE = _obstacle("box"), _obstacle("shuttle")
#: Half the field's size along x and y: the field spans ±FIELD_HALF_M around the origin.
FIELD_HALF_M = (SPEC.field.size_m[0] / 2.0, SPEC.field.size_m[1] / 2.0)
PARKED_INSET_M = 0.25
#: Where obstacles wait when a phase does not use them: two corners of the field.
PARKED = {
    "box": (PARKED_INSET_M - FIELD_HALF_M[0], PARKED_INSET_M - FIELD_HALF_M[1]),
    "shuttle": (PARKED_INSET_M - FIELD_HALF_M[0], FIELD_HALF_M[1] - PARKED_INSET_M),
}
