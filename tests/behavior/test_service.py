"""The behavior adapter on the in-memory bus: a ``pass`` task starts the machine; garbage and
another robot's cues on its keys are dropped and counted, and the machine goes on."""

from __future__ import annotations

import msgpack

from schemas import keys
from schemas.codec import decode, encode
from schemas.learning import BehaviorState, ModuleRequest, SelectorDecision
from schemas.modules import Outcome
from schemas.tasks import TaskRequest
from services.behavior.service import BehaviorSettings, attach
from services.runtime import MemoryBroker, MemoryBus, Node
from tests.learner.approach_fakes import blob, frame


def test_bad_input_is_dropped_and_counted_and_the_pass_goes_on() -> None:
    broker = MemoryBroker()
    node = Node(MemoryBus(broker), "behavior", "hoap1", "w")
    attach(node, BehaviorSettings(world="w", robot="hoap1"), 120)
    other = MemoryBus(broker)
    asked: list[ModuleRequest] = []
    states: list[BehaviorState] = []
    other.subscribe(
        keys.module_request("w", "hoap1"),
        lambda _k, payload: asked.append(decode(payload, ModuleRequest)),
    )
    other.subscribe(
        keys.behavior_state("w", "hoap1"),
        lambda _k, payload: states.append(decode(payload, BehaviorState)),
    )
    other.put(keys.task("w", "hoap1"), encode(TaskRequest(robot="hoap1", task="pass", episode=0)))
    other.put(keys.cues("w", "hoap1"), b"\x93garbage")
    hoap2_cues = frame(1, [blob("ball", (80.0, 90.0))], 1.0, robot="hoap2")
    other.put(keys.cues("w", "hoap1"), encode(hoap2_cues))
    other.put(keys.decision("w", "hoap1"), msgpack.packb({"robot": "hoap1", "reason": 3}))
    arrived = SelectorDecision(
        robot="hoap1", module="approach", reason="arrived: left", outcome=Outcome.arrived
    )
    other.put(keys.decision("w", "hoap1"), encode(arrived))
    node.drain()
    assert [r.module for r in asked] == ["approach", "kick_partner"]
    assert [s.reason for s in states] == ["kicks first", "in position"]
    health = node.health()
    assert health.dropped_invalid == 3 and health.handler_errors == 0
    node.close()
    other.close()
