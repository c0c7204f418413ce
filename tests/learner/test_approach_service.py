"""The humanoid learner on the in-memory bus: trains on save, survives a restart."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from schemas import keys
from schemas.learning import ModelAnnouncement
from schemas.tasks import TaskRequest
from services.learner.approach_service import attach_humanoid, dataset_path
from services.learner.babbling import Dataset
from services.models.names import MAPS_MODEL, STATIC_FLOW_MODEL
from services.models.static_flow import static_flow_bytes, static_flow_from_bytes
from services.runtime import MemoryBroker, MemoryBus, Node
from services.runtime.outbox import Outbox
from tests.learner.approach_fakes import WALKS, description

torch.set_num_threads(1)


def fill(dataset: Dataset) -> None:
    rng = np.random.default_rng(0)
    dataset.append({"kind": "kick_target", "r_px": [80.0, 105.0]})
    for i in range(120):
        primitive = WALKS[i % len(WALKS)]
        a, r = rng.uniform(0, 1, 2), rng.uniform(10, 110, 2)
        record = {"kind": "sample", "object": "ball", "primitive": primitive, "a": a.tolist()}
        dataset.append(record | {"r_px": r.tolist(), "dr_px": (5 * a).tolist()})
        dataset.append(
            {"kind": "static_flow", "primitive": primitive, "flow_px": np.ones((24, 2)).tolist()}
        )


def start(broker: MemoryBroker, store) -> Node:  # type: ignore[no-untyped-def]
    node = Node(MemoryBus(broker), "learner", "hoap1", "w")
    attach_humanoid(Outbox(node, store), description(), store, train_steps=20)
    node.drain()
    return node


def test_a_restarted_learner_serves_the_same_versions(tmp_path) -> None:  # type: ignore[no-untyped-def]
    fill(Dataset(dataset_path(tmp_path, "hoap1")))
    broker = MemoryBroker()
    listener = Node(MemoryBus(broker), "selector", "hoap1", "w")
    heard: list[ModelAnnouncement] = []
    listener.subscribe(keys.models("w", "hoap1"), ModelAnnouncement, heard.append)
    learner = start(broker, tmp_path)
    orchestrator = Node(MemoryBus(broker), "orchestrator", "hoap1", "w")
    tasks = orchestrator.publisher(keys.task("w", "hoap1"), TaskRequest)
    tasks.put(TaskRequest(robot="hoap1", task="save", episode=0))
    learner.drain()
    listener.drain()
    first = {a.model_name: a for a in heard}
    assert set(first) == {MAPS_MODEL, STATIC_FLOW_MODEL}
    assert first[MAPS_MODEL].version == 1 and first[MAPS_MODEL].metrics["samples"] == 120
    learner.close()  # killed: nothing in memory survives

    heard.clear()
    start(broker, tmp_path).close()
    listener.drain()
    again = {a.model_name: a for a in heard}
    for name in (MAPS_MODEL, STATIC_FLOW_MODEL):
        assert (again[name].version, again[name].sha256) == (
            first[name].version,
            first[name].sha256,
        )


def test_static_flows_of_other_shapes_are_refused_on_load() -> None:
    flows = {"walk": np.ones((24, 2)), "turn": np.zeros((24, 2))}
    assert static_flow_from_bytes(static_flow_bytes(flows)).keys() == flows.keys()
    with pytest.raises(ValueError, match=r"same N windows: walk \(24, 2\), turn \(23, 2\)"):
        static_flow_from_bytes(static_flow_bytes(flows | {"turn": np.zeros((23, 2))}))
    with pytest.raises(ValueError, match=r"walk \(24, 3\)"):
        static_flow_from_bytes(static_flow_bytes({"walk": np.ones((24, 3))}))
