"""The empty floor in motion is matched by the mobile robot's vision, so it is no obstacle.

Stage 3 finds obstacles as windows whose flow is unmatched or unlike the floor's; with the
default match-distinctness threshold the near floor's smooth noise left about half the windows
unmatched whenever the robot moved, and every episode "saw" an obstacle filling the view.
"""

from __future__ import annotations

import numpy as np

from orchestrator.sketch.processes import mobile_vision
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
            flow = [vision.cues(frame).flow_px for frame in frames][-1]
            fractions.append(np.isfinite(flow).all(axis=1).mean())
    finally:
        core.close()
    return float(np.mean(fractions))


def test_the_moving_floor_is_matched_with_the_mobile_settings() -> None:
    """While the robot drives, most windows on the empty floor find their match."""
    assert _matched_fraction(mobile_vision()) > 0.8


def test_the_mobile_settings_still_refuse_flow_on_a_textureless_view() -> None:
    """Lowered for the floor, the distinctness threshold still leaves flat content unmatched."""
    core = SimCore(load_world("sketch"), seed=3, wall_clock_s=FakeClock())
    try:
        vision = VisionCore(core.description("mobile"), mobile_vision())
        frames = [
            m for _, m in run_command(core, "mobile", "qf_qf", 1) if isinstance(m, CameraImage)
        ]
    finally:
        core.close()
    flat = np.full_like(frames[0].image, 128)
    flows = [vision.cues(f.model_copy(update={"image": flat})).flow_px for f in frames]
    assert len(flows) > 1 and np.isnan(flows[-1]).all()
