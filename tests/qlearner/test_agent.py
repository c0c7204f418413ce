"""The qlearner's decision loop on the coordination task: an obstacle that the flow shows in
the path makes it turn away, the same view without one leaves pursuit in charge."""

from __future__ import annotations

import numpy as np

from schemas.commands import PrimitiveStatus
from schemas.cues import Blob, VisionCues
from schemas.tasks import TaskRequest
from services.learner.motion_basis import fit_basis
from services.qlearner.agent import SketchAgent
from sim.core import SimCore
from sim.world import load_world

XS, YS = np.meshgrid(np.linspace(12, 148, 7), np.linspace(12, 108, 7))
CENTERS = np.stack([XS.ravel(), YS.ravel()], axis=1)
SPEED = {"q": 2.0, "s": 1.0, "t": 0.0}


def _wheels(name: str) -> tuple[float, float]:
    """Left and right wheel speeds from a primitive's name, e.g. ``qf_sb``."""

    def one(part: str) -> float:
        return SPEED[part[0]] * (-1.0 if part.endswith("b") else 1.0)

    left, right = name.split("_")
    return one(left), one(right)


def _flows(actions: list[str]) -> np.ndarray:
    """A turn moves the image sideways, driving moves the floor down it, faster lower down."""
    down = np.tile([0.0, 1.0], (49, 1)) * (0.5 + CENTERS[:, 1:] / 60)
    side = np.tile([1.0, 0.0], (49, 1))
    flows = []
    for action in actions:
        left, right = _wheels(action)
        flows.append(1.5 * (right - left) * side + 1.2 * (left + right) * down)
    return np.array(flows)


def _agent() -> tuple[SketchAgent, np.ndarray]:
    core = SimCore(load_world("sketch"), seed=0, world_name="test")
    try:
        description = core.description("mobile")
    finally:
        core.close()
    agent = SketchAgent(description)
    flows = _flows(agent.actions)
    agent.set_basis(fit_basis(agent.actions, flows, CENTERS))
    return agent, flows


def _finish(agent: SketchAgent, primitive: str, flow: np.ndarray, seq: int) -> str:
    """Finish the outstanding command with ``flow`` seen and the target ahead; the next one."""
    target = Blob(label="target", center_px=(80.0, 20.0), area_px=150.0, bbox_px=(74, 8, 12, 24))
    cues = VisionCues(
        robot="mobile",
        frame_index=seq,
        command_seq=seq,
        last_of_command=True,
        blobs=[target],
        flow_centers_px=CENTERS,
        flow_px=flow,
        compensated_flow_px=flow,
        latency_s=0.0,
    )
    agent.on_cues(cues)
    status = PrimitiveStatus(
        robot="mobile", command_seq=seq, primitive=primitive, state="done", duration_s=0.3
    )
    out = agent.on_status(status)
    assert out.command is not None
    return out.command.primitive


def test_an_obstacle_in_the_path_turns_the_robot_away_and_none_leaves_pursuit() -> None:
    agent, flows = _agent()
    first = agent.on_task(TaskRequest(seq=1, robot="mobile", task="coordinate", episode=1))
    assert first.command is not None
    primitive = first.command.primitive
    expected = flows[agent.actions.index(primitive)]
    # The floor flows as expected: nothing stands out, pursuit decides.
    primitive = _finish(agent, primitive, expected, 1)
    assert agent.modes == {"pursue": 1, "avoid": 0, "pass": 0, "search": 0}
    # Now a block of windows a little left of centre, rows 2–4, does not move at all.
    expected = flows[agent.actions.index(primitive)]
    seen = expected.copy()
    block = [r * 7 + c for r in range(2, 5) for c in range(2, 4)]
    seen[block] = expected[block] + np.array([0.0, 6.0])
    turn = _finish(agent, primitive, seen, 2)
    assert agent.modes["avoid"] == 1
    left, right = _wheels(turn)
    assert left > right and left + right == 0.0  # a turn to the right on the spot: away
    # The experimenter's idle request ends the episode: the robot reports it, by mode.
    ended = agent.on_task(TaskRequest(seq=2, robot="mobile", task="idle", episode=2)).report
    assert ended is not None and ended.episode == 1 and ended.reason == "ended"
    assert ended.metrics["pursue_actions"] == 1.0 and ended.metrics["avoid_actions"] == 1.0
    assert agent.on_task(TaskRequest(seq=3, robot="mobile", task="idle", episode=3)).report is None
