"""Self-motion compensation on rendered kicks: after the robot has learned the static scene's
flow of its own kicks, a ball lying still in view during a kick keeps a still compensated
trace, while the trace as seen sways with the robot."""

from __future__ import annotations

import numpy as np
import pytest

from schemas.commands import PrimitiveCommand, PrimitiveStatus, SimFixture
from schemas.learning import SelectorDecision
from schemas.sensors import CameraImage
from schemas.tasks import TaskRequest
from services.learner.kicking import KickLearner
from services.models.names import KICK_FLOW_MODEL
from services.models.static_flow import static_flow_from_bytes
from services.perception.kick_trace import KickTrace
from services.runtime.outputs import Stored
from services.vision.core import VisionConfig, VisionCore
from sim.core import SimCore, robot_placements
from sim.world import load_world
from tests.sim.conftest import FakeClock

pytestmark = pytest.mark.slow
HOME = (-2.5, 0.0)
KICK = {"hip_yaw": 0.0, "swing": 1.0}


def _kick(core: SimCore, vision: VisionCore, learner: KickLearner, seq: int) -> KickTrace:
    """One left kick while the learner watches; its static flow goes to the vision after."""
    learner.on_task(TaskRequest(robot="robot", task="kick_watch", episode=seq))
    trace = KickTrace()
    out = core.command(PrimitiveCommand(seq=seq, robot="robot", primitive="kick_left", params=KICK))
    for _ in range(100_000):
        for _, message in out:
            if isinstance(message, PrimitiveStatus):
                vision.on_status(message)
                learner.on_status(message)
            if isinstance(message, CameraImage):
                cues = vision.cues(message)
                learner.on_cues(cues)
                trace.add(cues)
        if any(isinstance(m, PrimitiveStatus) and m.state != "running" for _, m in out):
            break
        out = core.step()
    values = {"ball_x_px": 0.0, "ball_y_px": 0.0, "pole_x_px": 0.0, "pole_y_px": 0.0}
    kicked = SelectorDecision(
        robot="robot",
        module="kick_learn",
        chosen="kick_left",
        params=KICK,
        values=values,
        reason="kicked",
    )
    for output in learner.on_decision(kicked):
        if isinstance(output, Stored) and output.model_name == KICK_FLOW_MODEL:
            for primitive, flow in static_flow_from_bytes(output.payload).items():
                vision.set_static_flow(primitive, flow)
    return trace


@pytest.mark.xfail(
    strict=True,
    reason="measured: the block-matching windows see almost none of the kick's sway (median "
    "0.04 px a frame) while a still ball 0.35 m ahead sways 4.7 px; compensated 4.1 px",
)
def test_a_still_ball_keeps_a_still_trace_once_the_kicks_flow_is_learned() -> None:
    world = robot_placements(load_world("kick"), ["robot=hoap1"])
    core = SimCore(world, seed=1, wall_clock_s=FakeClock())
    try:
        description = core.description("robot")
        vision, learner = VisionCore(description, VisionConfig()), KickLearner(description)
        core.fixture(SimFixture(action="place_ball", x_m=HOME[0] - 1.0, y_m=0.0))  # behind
        for seq in (1, 2, 3):  # kicks at nothing: the robot learns its sway
            _kick(core, vision, learner, seq)
        core.fixture(SimFixture(action="place_ball", x_m=HOME[0] + 0.35, y_m=-0.12))
        trace = _kick(core, vision, learner, 4)
    finally:
        core.close()
    assert len(trace.points) > 10, "the ball was in view through the kick"
    seen, compensated = np.ptp(trace.seen_px, axis=0), np.ptp(trace.points_px, axis=0)
    assert seen.max() > 3.0, f"the sway moves the ball's image: {seen}"
    assert compensated.max() < 0.5 * seen.max(), f"compensated {compensated}, seen {seen}"
