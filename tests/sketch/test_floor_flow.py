"""The empty floor in motion is matched by the mobile robot's vision, so it is no obstacle.

Stage 3 finds obstacles as windows whose flow is unmatched or unlike the floor's; with the
default match-distinctness threshold the near floor's smooth noise left about half the windows
unmatched whenever the robot moved, and every episode "saw" an obstacle filling the view.
"""

from __future__ import annotations

import numpy as np

from orchestrator.envs.sketch import MOBILE_VISION
from schemas.sensors import CameraImage
from services.vision.core import VisionConfig, VisionCore
from sim.core import SimCore
from sim.world import load_world
from tests.sim.conftest import FakeClock, run_command


def _matched_fraction(config: VisionConfig) -> float:
    """Fraction of windows matched at the last frame of each of a few driving actions."""
    core = SimCore(load_world("sketch"), seed=3, wall_clock_s=FakeClock())
    try:
        vision = VisionCore(core.description("mobile"), config)
        fractions = []
        for seq, primitive in enumerate(["qf_qf", "sf_sf", "qf_sf", "sb_sb", "qf_qf"], start=1):
            frames = [
                m
                for _, m in run_command(core, "mobile", primitive, seq)
                if isinstance(m, CameraImage)
            ]
            flow = [vision.on_image(frame).flow_px for frame in frames][-1]
            fractions.append(np.isfinite(flow).all(axis=1).mean())
    finally:
        core.close()
    return float(np.mean(fractions))


def test_the_moving_floor_is_matched_with_the_mobile_settings() -> None:
    assert _matched_fraction(MOBILE_VISION) > 0.8


def test_the_default_distinctness_leaves_much_of_the_moving_floor_unmatched() -> None:
    strict = MOBILE_VISION.model_copy(
        update={"min_contrast_per_px": VisionConfig().min_contrast_per_px}
    )
    assert _matched_fraction(strict) < 0.7
