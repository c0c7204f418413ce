"""The qlearner's decision loop on the coordination task: an obstacle that the flow shows in
the path makes it turn away, the same view without one leaves pursuit in charge."""

from __future__ import annotations

from typing import TypeVar

import numpy as np

from schemas.commands import PrimitiveCommand, PrimitiveStatus
from schemas.cues import Blob, VisionCues
from schemas.tasks import TaskReport, TaskRequest
from services.models.motion_basis import fit_basis
from services.perception.geometry import Rigid
from services.qlearner.core import SketchAgent
from services.runtime.outputs import Output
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


T = TypeVar("T")


def _one(outputs: list[Output], kind: type[T] = PrimitiveCommand) -> T | None:  # type: ignore[assignment]
    """The one output of ``kind`` among an agent's outputs, if any."""
    found = [o for o in outputs if isinstance(o, kind)]
    assert len(found) <= 1
    return found[0] if found else None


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


def _finish(
    agent: SketchAgent,
    primitive: str,
    flow: np.ndarray,
    seq: int,
    more: list[Blob] | None = None,
    stamp_s: float = 0.0,
    centers: np.ndarray = CENTERS,
) -> str:
    """Finish the outstanding command with ``flow`` seen and the target ahead (and ``more``
    blobs at ``stamp_s``); the next one."""
    target = Blob(label="target", center_px=(80.0, 20.0), area_px=150.0, bbox_px=(74, 8, 12, 24))
    cues = VisionCues(
        stamp_s=stamp_s,
        robot="mobile",
        frame_index=seq,
        command_seq=seq,
        last_of_command=True,
        blobs=[target, *(more or [])],
        flow_centers_px=centers,
        flow_px=flow,
        compensated_flow_px=flow,
        latency_s=0.0,
    )
    agent.on_cues(cues)
    status = PrimitiveStatus(
        robot="mobile", command_seq=seq, primitive=primitive, state="done", duration_s=0.3
    )
    command = _one(agent.on_status(status), PrimitiveCommand)
    assert command is not None
    return command.primitive


def test_an_obstacle_in_the_path_turns_the_robot_away_and_none_leaves_pursuit() -> None:
    agent, flows = _agent()
    first = _one(agent.on_task(TaskRequest(seq=1, robot="mobile", task="coordinate", episode=1)))
    assert first is not None
    primitive = first.primitive
    expected = flows[agent.actions.index(primitive)]
    # The floor flows as expected: nothing stands out, pursuit decides.
    primitive = _finish(agent, primitive, expected, 1)
    assert agent.modes == {"pursue": 1, "avoid": 0, "pass": 0, "search": 0, "yield": 0}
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
    idle = TaskRequest(seq=2, robot="mobile", task="idle", episode=2)
    ended = _one(agent.on_task(idle), TaskReport)
    assert ended is not None and ended.episode == 1 and ended.reason == "ended"
    assert ended.metrics["pursue_actions"] == 1.0 and ended.metrics["avoid_actions"] == 1.0
    assert agent.on_task(TaskRequest(seq=3, robot="mobile", task="idle", episode=3)) == []


def _floor_flows(agent: SketchAgent, centers: np.ndarray) -> np.ndarray:
    """Each action's flow over the floor in one frame: a wheel unit drives 1 cm and turns
    0.05 rad about the axle's middle, 8 cm behind the lens."""
    assert agent.floor is not None
    axle, flows = np.array([-0.08, 0.0]), []
    for action in agent.actions:
        left, right = _wheels(action)
        turn = Rigid(0.025 * (right - left), (0.0, 0.0))
        ahead = np.array([0.005 * (left + right), 0.0])
        robot = Rigid(turn.angle_rad, tuple(axle - turn.apply(axle) + turn.apply(ahead)))
        seen = []
        for c in centers:
            point = agent.floor.point(c)
            assert point is not None  # the centres are on the floor
            seen.append(agent.floor.pixel(robot.inverse().apply(point)))
        flows.append(np.array(seen) - centers)
    return np.array(flows)


def test_a_mover_crossing_the_way_makes_the_coordinator_yield() -> None:
    agent, _ = _agent()
    centers = CENTERS[CENTERS[:, 1] > 40]  # on the floor
    flows = _floor_flows(agent, centers)
    agent.set_basis(fit_basis(agent.actions, flows, centers))
    assert agent.guard is not None and agent.floor is not None
    modes: list[int] = []
    for episode, mover in enumerate((False, True), start=1):
        request = TaskRequest(seq=episode, robot="mobile", task="coordinate", episode=episode)
        first = _one(agent.on_task(request))
        assert first is not None
        primitive, seq = first.primitive, first.seq
        for k in range(1, 9):
            # 0.6 m ahead of the start, coming in from the left at 0.15 m/s (0.045 m a
            # decision), seen from where the robot's own motion (2 frames of it) takes it.
            ran = agent.guard.motions[agent.actions.index(primitive)].scaled(2)
            here = ran.then(agent.guard.tracks.pose).inverse()
            pixel = agent.floor.pixel(here.apply(np.array([0.6, 0.45 - 0.045 * k])))
            assert pixel is not None
            u, v = pixel
            box = Blob(
                label="obstacle",
                center_px=(u, v - 6),
                area_px=120,
                bbox_px=(0, round(v) - 12, 1, 13),
            )
            expected = flows[agent.actions.index(primitive)]
            more = [box] if mover else []
            primitive = _finish(agent, primitive, expected, seq, more, 0.3 * k, centers)
            seq += 1
        modes.append(agent.modes["yield"])
    assert modes[0] == 0 and modes[1] > 0
