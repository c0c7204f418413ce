"""The experimenter's gate: decisions only at a held command or a resting brain; an unanswered
request is sent again until a command of it comes, and a brain drops the copy."""

from __future__ import annotations

import time

import pytest

from orchestrator import gate as gate_mod
from orchestrator.gate import Gate, GateTimeout
from schemas import keys
from schemas.commands import PrimitiveStatus, SimFixture
from services.runtime import MemoryBroker, MemoryBus, Node
from services.runtime.repeats import Repeats


def _gate() -> tuple[Gate, Node, list[SimFixture]]:
    broker = MemoryBroker()
    node = Node(MemoryBus(broker), "orchestrator", "r", "w")
    sim = Node(MemoryBus(broker), "sim", "all", "w")
    released: list[SimFixture] = []
    sim.subscribe(keys.fixture("w"), SimFixture, released.append)
    fixtures = node.publisher(keys.fixture("w"), SimFixture)
    return Gate(node, fixtures, "w", "r"), sim, released


def _queued(seq: int) -> PrimitiveStatus:
    return PrimitiveStatus(robot="r", command_seq=seq, primitive="go", state="queued")


def test_over_is_asked_only_at_a_held_command_and_the_rest_are_released() -> None:
    gate, sim, released = _gate()
    asked: list[int] = []
    commands = iter(range(1, 4))

    def pump() -> None:
        if gate.held is None:
            gate._on_status(_queued(next(commands)))

    def over() -> bool:
        assert gate.held is not None
        asked.append(gate.held.command_seq)
        return gate.held.command_seq == 3

    gate.run(pump, over, lambda: False, 5.0, "test")
    assert asked == [1, 2, 3]
    assert gate.held is not None and gate.held.command_seq == 3, "the last one stays held"
    sim.drain()
    assert [f.action for f in released] == ["release_robot", "release_robot"]


def test_an_unanswered_request_is_sent_again(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(gate_mod, "RESEND_S", 0.01)
    gate, _, _ = _gate()
    sent: list[float] = []

    def resend() -> None:
        sent.append(time.monotonic())
        if len(sent) == 3:
            gate._on_status(_queued(1))

    gate.run(lambda: time.sleep(0.005), lambda: True, lambda: False, 5.0, "test", resend)
    assert len(sent) == 3
    with pytest.raises(GateTimeout):
        gate.run(lambda: time.sleep(0.005), lambda: False, lambda: False, 0.05, "test")


def test_a_brain_drops_a_copy_of_the_request_before() -> None:
    repeats = Repeats()
    assert repeats.fresh("pursue", 3, 0)
    assert not repeats.fresh("pursue", 3, 0), "the copy sent again"
    assert repeats.fresh("pursue", 3, 1), "the same episode run again is new"
    assert repeats.fresh("pursue", 3, 0)
