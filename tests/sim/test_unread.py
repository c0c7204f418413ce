"""What nobody reads is not made: a camera, a reading or the clock without a subscriber is not
rendered or built, its sequence numbers still count, and the world steps exactly the same."""

from __future__ import annotations

from schemas import keys
from schemas.commands import PrimitiveCommand, SimClock
from schemas.referee import RefereeState
from schemas.sensors import CameraImage, Proprioception
from services.runtime import MemoryBroker, MemoryBus, Node
from sim.core import Outgoing, SimCore
from sim.service import SimService
from sim.world import load_world
from tests.sim.conftest import FakeClock


def _walk(core: SimCore, robot: str) -> Outgoing:
    out = core.command(
        PrimitiveCommand(
            seq=1, robot=robot, primitive="forward_walk_left", params={"stride": 0.5, "drift": 0}
        )
    )
    for _ in range(240):
        out += core.step()
    return out


def test_unread_keys_are_skipped_and_the_world_steps_the_same() -> None:
    layout = load_world("approach")
    everything = SimCore(layout, seed=0, wall_clock_s=FakeClock())
    robot = next(iter(everything.robots))
    read = {keys.referee_state(everything.world_name)}
    some = SimCore(layout, seed=0, wall_clock_s=FakeClock())
    some.wanted = read.__contains__
    try:
        full, part = _walk(everything, robot), _walk(some, robot)
        kinds = {type(m) for _, m in part}
        assert RefereeState in kinds
        assert not kinds & {CameraImage, Proprioception, SimClock}, "nothing unread was built"
        assert len(some.render_s) == 0 < len(everything.render_s), "no camera was rendered"
        frames = [m for _, m in full if isinstance(m, CameraImage)]
        assert some.robots[robot].frame_index == frames[-1].frame_index
        states = [m for _, m in full if isinstance(m, RefereeState)]
        assert [m for _, m in part if isinstance(m, RefereeState)] == states, "the same world"
        # The next frame anyone reads carries the index and seq it would have had.
        some.wanted = lambda _key: True
        everything_next, some_next = (
            next(m for _, m in core.step() + core.step() if isinstance(m, SimClock))
            for core in (everything, some)
        )
        assert some_next.seq == everything_next.seq
    finally:
        everything.close()
        some.close()


def test_the_service_renders_a_camera_once_a_subscriber_reads_it() -> None:
    broker = MemoryBroker()
    core = SimCore(load_world("approach"), seed=0, world_name="w", wall_clock_s=FakeClock())
    robot = next(iter(core.robots))
    service = SimService(Node(MemoryBus(broker), "sim", "all", "w"), core)
    try:
        core.command(
            PrimitiveCommand(seq=1, robot=robot, primitive="idle", params={"duration": 1.0})
        )
        for _ in range(30):
            service.run_once()
        assert not core.render_s, "nobody reads the camera yet"
        reader = Node(MemoryBus(broker), "vision", robot, "w")
        frames: list[CameraImage] = []
        reader.subscribe(keys.camera("w", robot), CameraImage, frames.append)
        for _ in range(30):
            service.run_once()
        reader.drain()
        assert frames and frames[0].frame_index == 2, "the frames before it were counted"
    finally:
        core.close()
