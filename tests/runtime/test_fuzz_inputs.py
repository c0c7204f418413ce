"""Contract 3 under fuzzing: every key every service subscribes to gets random bytes, msgpack
garbage and messages that are well-formed but wrong (arrays of the wrong shape, NaN, a negative
seq); each service refuses them at decode, counts them, never lets them reach a handler, and
still answers its health query."""

from __future__ import annotations

from collections.abc import Callable, Iterator
from dataclasses import dataclass
from types import SimpleNamespace
from typing import Any

import msgpack
import numpy as np
import pytest
import zenoh
from hypothesis import given, settings
from hypothesis import strategies as st

from orchestrator.approach.graph import ApproachGraph
from orchestrator.sketch.run import SketchGraph
from schemas import keys
from schemas.base import Message
from schemas.codec import MAX_PAYLOAD_BYTES, DecodeError, decode, encode
from schemas.cues import VisionCues
from schemas.health import ServiceHealth
from schemas.sensors import CameraImage
from services.runtime import Node, ZenohBus
from tests.schemas.examples import example


@dataclass(frozen=True)
class Subscription:
    """One ``node.subscribe`` call of a service adapter."""

    node: Node
    key: str
    model: type[Message]

    def __str__(self) -> str:
        return f"{self.node.service}/{self.node.robot}:{self.key.split('/', 2)[-1]}"


@pytest.fixture(scope="module")
def graphs(tmp_path_factory: pytest.TempPathFactory) -> Iterator[list[Subscription]]:
    """The approach and the sketch graphs, and every subscription their services made."""
    made: list[Subscription] = []
    original = Node.subscribe

    def recording(node: Node, key: str, model: type[Message], *args: Any, **kw: Any) -> None:
        made.append(Subscription(node, key, model))
        original(node, key, model, *args, **kw)

    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(Node, "subscribe", recording)
        approach = ApproachGraph("hoap1", seed=0, store_dir=tmp_path_factory.mktemp("approach"))
        sketch = SketchGraph(tmp_path_factory.mktemp("sketch"), seed=0)
    try:
        yield made
    finally:
        approach.close()
        sketch.close()


# -- payloads --------------------------------------------------------------------------------
_scalars: st.SearchStrategy[object] = (
    st.none() | st.booleans() | st.integers(-(2**63), 2**64 - 1) | st.floats()
)
_scalars |= st.text(max_size=12) | st.binary(max_size=24)
_garbage = st.recursive(
    _scalars,
    lambda inner: st.lists(inner, max_size=4) | st.dictionaries(st.text(max_size=8), inner),
    max_leaves=12,
)


def _is_array(value: object) -> bool:
    return isinstance(value, dict) and set(value) == {"dtype", "shape", "data"}


def _wrong_arrays(array: dict[str, Any]) -> list[dict[str, Any]]:
    """Well-formed wire arrays that the field must refuse: transposed, flat, NaN, ±inf."""
    values = np.frombuffer(array["data"], array["dtype"]).reshape(array["shape"])
    floats = values.astype("<f8")
    cases = [floats[::-1].T.copy(), floats.reshape(-1), np.full_like(floats, np.nan)]
    cases += [np.full_like(floats, np.inf), np.zeros(values.shape, "<i4")]
    wire = [{"dtype": a.dtype.str, "shape": list(a.shape), "data": a.tobytes()} for a in cases]
    return [w for w in wire if w["shape"] != array["shape"] or w["dtype"] != array["dtype"]]


@st.composite
def _payloads(draw: st.DrawFn, model: type[Message]) -> bytes:
    """Random bytes, msgpack garbage, or a valid ``model`` with one field made wrong."""
    kind = draw(st.sampled_from(["bytes", "garbage", "field", "array", "seq"]))
    if kind == "bytes":
        return draw(st.binary(max_size=512))
    if kind == "garbage":
        return msgpack.packb(draw(_garbage), use_bin_type=True)
    seed = draw(st.integers(0, 2**32 - 1))
    wire = msgpack.unpackb(encode(example(model, np.random.default_rng(seed))), raw=False)
    arrays = sorted(name for name, value in wire.items() if _is_array(value))
    if kind == "array" and arrays:
        name = draw(st.sampled_from(arrays))
        wire[name] = draw(st.sampled_from(_wrong_arrays(wire[name])))
    elif kind == "field":
        wire[draw(st.sampled_from(sorted(wire)))] = draw(_garbage)
    else:
        wire["seq"] = draw(st.integers(-(2**63), -1))
    return msgpack.packb(wire, use_bin_type=True)


def _refused(payload: bytes, model: type[Message]) -> bool:
    try:
        decode(payload, model)
    except DecodeError:
        return True
    return False


def _health(node: Node) -> ServiceHealth:
    """What ``node`` answers on its health key, asked over the bus."""
    [answer] = node.query(keys.health(node.world, node.service, node.robot), ServiceHealth)
    return answer


# -- tests -----------------------------------------------------------------------------------
def test_every_service_and_key_is_fuzzed(graphs: list[Subscription]) -> None:
    assert {s.node.service for s in graphs} >= {"sim", "vision", "learner", "selector", "qlearner"}
    for target in graphs:
        _fuzz(target)


def _fuzz(target: Subscription) -> None:
    """Bad payloads on ``target``'s key: each invalid one is dropped and counted, none reaches
    a handler, and the service still answers its health query."""
    node = target.node

    @settings(max_examples=12, deadline=None, database=None, derandomize=True)
    @given(payload=_payloads(target.model))
    def one(payload: bytes) -> None:
        before = node.health()
        node.bus.put(target.key, payload)
        node.drain()
        after = _health(node)
        assert after.received == before.received + 1
        if _refused(payload, target.model):
            assert after.dropped_invalid == before.dropped_invalid + 1
            assert after.handler_errors == before.handler_errors, after.last_error
            dropped = before.dropped_by_key.get(target.key, 0) + 1
            assert after.dropped_by_key[target.key] == dropped

    one()


def test_cues_with_a_transposed_flow_are_refused_at_decode(graphs: list[Subscription]) -> None:
    """49 windows whose flow comes as 2×49, on the cues key of a learner waiting for them."""
    target = next(s for s in graphs if s.node.service == "qlearner" and s.model is VisionCues)
    good = example(VisionCues, np.random.default_rng(0))
    flow = np.zeros((2, 49))
    bad = good.model_copy(
        update={"flow_centers_px": np.zeros((49, 2)), "flow_px": flow, "compensated_flow_px": flow}
    )
    before = target.node.health()
    target.node.bus.put(target.key, encode(bad))
    assert target.node.drain() == 0
    after = _health(target.node)
    assert after.dropped_invalid == before.dropped_invalid + 1
    assert after.handler_errors == before.handler_errors
    assert "flow_px" in after.last_error and "(2, 49)" in after.last_error


class _FakeSession:
    """Just enough of a zenoh session to hand a ZenohBus's callbacks to the test."""

    def __init__(self) -> None:
        self.callbacks: dict[str, Callable[[Any], None]] = {}

    def declare_subscriber(self, key: str, callback: Callable[[Any], None]) -> _FakeSession:
        self.callbacks[key] = callback
        return self

    declare_queryable = declare_subscriber

    def undeclare(self) -> None: ...

    def close(self) -> None: ...


@dataclass
class _HugeZBytes:
    """A sample's payload whose bytes must never be copied out."""

    size: int

    def __len__(self) -> int:
        return self.size

    def to_bytes(self) -> bytes:
        raise AssertionError("an oversize payload was copied")


def test_an_oversize_sample_is_refused_before_it_is_copied_or_decoded(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    session = _FakeSession()
    monkeypatch.setattr(zenoh, "open", lambda config: session)
    monkeypatch.setattr(msgpack, "unpackb", _never_called)
    node = Node(ZenohBus(zenoh.Config()), "vision", "hoap1", "w")
    handled: list[CameraImage] = []
    key = keys.camera("w", "hoap1")
    node.subscribe(key, CameraImage, handled.append)
    sample = SimpleNamespace(key_expr=key, payload=_HugeZBytes(MAX_PAYLOAD_BYTES + 1))
    session.callbacks[key](sample)
    assert node.drain() == 0 and not handled
    assert node.dropped_invalid == 1 and node.dropped_by_key[key] == 1
    assert "too_large" in node.last_error
    node.close()


def _never_called(*args: object, **kw: object) -> None:
    raise AssertionError("an oversize payload was unpacked")
