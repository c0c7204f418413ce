"""Flow on frames rendered by the sim: a known motion of the mobile robot gives the right flow.

The robot is moved by the experimenter's fixture between two frames (a small, exactly known
turn or shift), so the expected image motion does not depend on wheel dynamics.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from schemas.commands import SimFixture
from schemas.referee import RefereeState
from schemas.sensors import CameraImage
from services.vision.core import VisionConfig, VisionCore
from sim.core import SimCore
from sim.world import load_world
from tests.sim.conftest import FakeClock, run_command


def _flow_after(dx_m: float, dyaw_rad: float) -> tuple[np.ndarray, float]:
    """Median flow between a frame and one taken after moving the robot; and the fov."""
    core = SimCore(load_world("sketch"), seed=5, wall_clock_s=FakeClock())
    try:
        description = core.description("mobile")
        vision = VisionCore(description, VisionConfig())
        state = next(m for _, m in [core.referee_state()] if isinstance(m, RefereeState))
        pose = next(b for b in state.bodies if b.name == "mobile")
        frames = [
            m for _, m in run_command(core, "mobile", "st_st", 1) if isinstance(m, CameraImage)
        ]
        vision.cues(frames[-1])
        yaw = pose.yaw_rad + dyaw_rad
        core.fixture(
            SimFixture(
                action="place_robot",
                target="mobile",
                x_m=pose.x_m + dx_m * math.cos(pose.yaw_rad),
                y_m=pose.y_m + dx_m * math.sin(pose.yaw_rad),
                yaw_rad=yaw,
            )
        )
        after = [
            m for _, m in run_command(core, "mobile", "st_st", 2) if isinstance(m, CameraImage)
        ]
        # The placement is the known motion here: the frame after it goes on from the one
        # before (unflagged), where an episode's placement makes vision forget.
        flow = vision.cues(after[0].model_copy(update={"placed": False})).flow_px
    finally:
        core.close()
    assert np.isfinite(flow).all(axis=1).mean() > 0.3, "flow mostly NaN on rendered frames"
    return np.nanmedian(flow, axis=0), description.camera.fov_deg


@pytest.mark.parametrize("sign", [1.0, -1.0], ids=["left", "right"])
def test_a_turn_moves_the_scene_the_other_way_by_the_lens_angle(sign: float) -> None:
    turn_rad = sign * math.radians(2.5)
    (dx_px, dy_px), fov_deg = _flow_after(0.0, turn_rad)
    expected_px = sign * 160 / 2 / math.tan(math.radians(fov_deg) / 2) * math.tan(abs(turn_rad))
    assert dx_px == pytest.approx(expected_px, abs=1.5)  # left turn: the scene moves right
    assert abs(dy_px) < 1.0


def test_driving_forward_moves_the_floor_down() -> None:
    (dx_px, dy_px), _ = _flow_after(0.03, 0.0)
    assert dy_px > 0.3 and abs(dx_px) < 1.0
