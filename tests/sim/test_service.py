"""The sim service on the in-memory bus: description query, lockstep through the bus, bad input
dropped or refused while the sim keeps running; and no brain code reads the referee."""

from __future__ import annotations

import re
from pathlib import Path

import msgpack

from schemas import keys
from schemas.codec import encode
from schemas.commands import (
    FixtureAck,
    PrimitiveCommand,
    PrimitiveStatus,
    RobotDescription,
    SimFixture,
)
from schemas.sensors import CameraImage
from schemas.topics import BRAIN_SERVICES, TOPICS
from services.runtime import MemoryBroker, MemoryBus, Node
from sim.core import SimCore
from sim.service import SimService, SimSettings, build_core
from tests.sim.conftest import FakeClock

REPO = Path(__file__).resolve().parents[2]


def _nodes(core: SimCore) -> tuple[SimService, Node]:
    broker = MemoryBroker()
    sim = SimService(Node(MemoryBus(broker), "sim", "all", core.world_name), core)
    brain = Node(MemoryBus(broker), "qlearner", "mobile", core.world_name)
    return sim, brain


def test_settings_build_a_core_with_a_spec_path(tmp_path: Path) -> None:
    spec = tmp_path / "rover.toml"
    spec.write_text((REPO / "sim/robots/mobile.toml").read_text())
    settings = SimSettings(
        _cli_parse_args=["--layout", "sketch", "--robot-spec", str(spec)], _cli_kebab_case=True
    )
    core = build_core(settings, FakeClock())
    try:
        assert list(core.robots) == ["rover"]
        assert core.description("rover").spec_name == "mobile"
    finally:
        core.close()


def test_lockstep_through_the_bus(core: SimCore) -> None:
    sim, brain = _nodes(core)
    world = core.world_name
    got: list[object] = []
    brain.subscribe(keys.camera(world, "mobile"), CameraImage, got.append)
    brain.subscribe(keys.primitive_status(world, "mobile"), PrimitiveStatus, got.append)
    brain.subscribe(keys.fixture_ack(world), FixtureAck, got.append)
    (description,) = brain.query(keys.description(world, "mobile"), RobotDescription)
    assert len(description.primitives) == 25

    cmd = brain.publisher(keys.cmd(world, "mobile"), PrimitiveCommand)
    for _ in range(20):
        assert not sim.run_once(wait_s=0.0), "no command yet: the sim waits"
    brain.bus.put(keys.cmd(world, "mobile"), b"\x93garbage")
    nan = {"seq": 7, "robot": "mobile", "primitive": "qf_qf", "params": {"x": float("nan")}}
    brain.bus.put(keys.cmd(world, "mobile"), msgpack.packb(nan))
    cmd.put(PrimitiveCommand(seq=1, robot="mobile", primitive="warp_drive"))
    cmd.put(PrimitiveCommand(seq=2, robot="mobile", primitive="sf_st"))
    advanced = sum(sim.run_once(wait_s=0.0) for _ in range(200))
    brain.drain()
    statuses = [m for m in got if isinstance(m, PrimitiveStatus)]
    assert [(s.command_seq, s.state) for s in statuses] == [
        (7, "refused"),  # not a command, but its seq can be read: answered
        (1, "refused"),
        (2, "running"),
        (2, "done"),
    ]
    assert statuses[0].primitive == "qf_qf" and statuses[0].reason.startswith("invalid: ")
    assert sim.node.dropped_invalid == 2
    assert advanced == 36, "0.3 s at 120 Hz, then it waits again"
    frames = [m for m in got if isinstance(m, CameraImage)]
    assert frames[-1].last_of_command and statuses[-1].last_frame_index == frames[-1].frame_index

    fixture = brain.publisher(keys.fixture(world), SimFixture)
    fixture.put(SimFixture(seq=4, action="place_robot", target="mobile", x_m=0.5, y_m=0.5))
    sim.run_once(wait_s=0.0)
    brain.drain()
    assert any(isinstance(m, FixtureAck) and m.ok and m.fixture_seq == 4 for m in got)
    assert abs(core.robots["mobile"].body.base_pose()[0][0] - 0.5) < 0.05
    assert encode(description)  # the description travels


def test_no_brain_code_subscribes_to_the_referee() -> None:
    for topic in TOPICS:
        if topic.name.startswith("referee"):
            assert not topic.subscribers & BRAIN_SERVICES, topic.name
    pattern = re.compile(r"referee")
    for service in sorted(BRAIN_SERVICES):
        for path in sorted((REPO / "services" / service).rglob("*.py")):
            text = path.read_text()
            assert not pattern.search(text), f"{path} mentions the referee"
            assert "from sim" not in text and "import sim" not in text, f"{path} imports sim"
