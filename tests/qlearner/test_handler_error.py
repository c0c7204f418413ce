"""One message that makes a brain's decision fail never leaves the robot without a command."""

from __future__ import annotations

from pathlib import Path

import pytest

from schemas import keys
from schemas.commands import PrimitiveCommand, PrimitiveStatus
from schemas.tasks import TaskRequest
from services.qlearner.service import QLearnerService, QLearnerSettings
from services.runtime import MemoryBroker, MemoryBus, Node
from sim.core import SimCore
from sim.world import load_world


def test_a_failed_decision_sends_the_last_command_again(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    core = SimCore(load_world("sketch"), seed=0, world_name="w")
    description = core.description("mobile")
    core.close()
    broker = MemoryBroker()
    brain = Node(MemoryBus(broker), "qlearner", "mobile", "w")
    experimenter = Node(MemoryBus(broker), "orchestrator", "mobile", "w")
    service = QLearnerService(
        brain, QLearnerSettings(world="w", robot="mobile", store_dir=tmp_path), description
    )
    sent: list[PrimitiveCommand] = []
    experimenter.subscribe(keys.cmd("w", "mobile"), PrimitiveCommand, sent.append)
    experimenter.publisher(keys.task("w", "mobile"), TaskRequest).put(
        TaskRequest(seq=1, robot="mobile", task="random", episode=1)
    )
    brain.drain()
    experimenter.drain()
    assert len(sent) == 1
    monkeypatch.setattr(service.agent, "_perceive", lambda *_: 1 / 0)
    # A refused command ends without cues, so the decision runs at once (and fails).
    experimenter.publisher(keys.primitive_status("w", "mobile"), PrimitiveStatus).put(
        PrimitiveStatus(robot="mobile", command_seq=1, primitive=sent[0].primitive, state="refused")
    )
    brain.drain()
    experimenter.drain()
    assert brain.handler_errors == 1, "the decision failed"
    assert [c.seq for c in sent] == [1, 2] and sent[1].primitive == sent[0].primitive
