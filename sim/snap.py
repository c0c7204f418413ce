"""One camera frame of a robot, saved as a PNG (``visuomotor snap --robot NAME out.png``)."""

from __future__ import annotations

from pathlib import Path

import cv2

from sim import spec as spec_mod
from sim.core import SimCore, robot_placements
from sim.world import load_world


def snap(robot_spec: str, out_path: str | Path, seed: int = 0, layout: str | None = None) -> Path:
    """Render what the robot sees at its start pose in its layout (sketch for a mobile body)."""
    spec = spec_mod.load(robot_spec)
    chosen = layout or ("sketch" if spec.kind == "mobile" else "pass")
    world = robot_placements(load_world(chosen), [robot_spec])
    core = SimCore(world, seed=seed)
    try:
        image = next(iter(core.robots.values())).body.camera_image()
    finally:
        core.close()
    out = Path(out_path)
    out.parent.mkdir(parents=True, exist_ok=True)
    if not cv2.imwrite(str(out), cv2.cvtColor(image, cv2.COLOR_RGB2BGR)):
        raise OSError(f"could not write {out}")
    return out
