"""Contract 3: bad payloads are dropped, counted and logged once; the next valid one is handled."""

from __future__ import annotations

import logging

import numpy as np
import pytest

from schemas import keys
from schemas.codec import DecodeError, decode, encode
from schemas.sensors import CameraImage
from services.runtime import MemoryBroker, MemoryBus, Node
from tests.schemas.examples import broken_image_payloads, example

KEY = keys.camera("w", "hoap1")


@pytest.fixture
def pair() -> tuple[Node, Node]:
    broker = MemoryBroker()
    sim = Node(MemoryBus(broker), "sim", "all", "w")
    return sim, Node(MemoryBus(broker), "vision", "hoap1", "w")


def _refusal(payload: bytes) -> str:
    """Why ``payload`` does not decode as a CameraImage (the reason a drop is logged under)."""
    with pytest.raises(DecodeError) as refused:
        decode(payload, CameraImage)
    return refused.value.kind


def test_each_bad_payload_is_dropped_and_the_next_valid_one_handled(pair, caplog) -> None:
    """Each bad payload is counted, logged once per reason, and the valid one still handled."""
    sender, receiver = pair
    handled: list[CameraImage] = []
    receiver.subscribe(KEY, CameraImage, handled.append)
    broken = broken_image_payloads()
    with caplog.at_level(logging.WARNING, logger="visuomotor"):
        for payload in broken.values():
            sender.bus.put(KEY, payload)
            sender.bus.put(KEY, payload)  # twice: logged once per key and reason
        sender.publisher(KEY, CameraImage).put(example(CameraImage, np.random.default_rng(0)))
        receiver.drain()
    assert receiver.dropped_invalid == 2 * len(broken)
    assert receiver.received == 2 * len(broken) + 1
    assert receiver.dropped_by_key[KEY] == 2 * len(broken)
    assert len(handled) == 1 and handled[0].frame_index == 3
    dropped_lines = [r for r in caplog.records if "dropped" in r.getMessage()]
    assert len(dropped_lines) == len({_refusal(p) for p in broken.values()})
    health = receiver.health()
    assert health.dropped_invalid == 2 * len(broken) and health.last_error


def test_a_failing_handler_is_counted_and_the_loop_goes_on(pair) -> None:
    """A handler that raises is counted and the next messages are still handled."""
    sender, receiver = pair
    seen: list[int] = []

    def handler(image: CameraImage) -> None:
        if image.frame_index == 0:
            raise RuntimeError("boom")
        seen.append(image.frame_index)

    receiver.subscribe(KEY, CameraImage, handler)
    publisher = sender.publisher(KEY, CameraImage)
    base = example(CameraImage, np.random.default_rng(1))
    for index in (0, 1, 2):
        publisher.put(base.model_copy(update={"frame_index": index}))
    assert receiver.drain() == 3
    assert seen == [1, 2] and receiver.handler_errors == 1
    assert "boom" in receiver.last_error


def test_publisher_refuses_another_model(pair) -> None:
    """A message of the wrong model raises and nothing goes out on the key."""
    sender, receiver = pair
    handled: list[CameraImage] = []
    receiver.subscribe(KEY, CameraImage, handled.append)
    with pytest.raises(TypeError, match="CameraImage"):
        sender.publisher(KEY, CameraImage).put(sender.health())  # type: ignore[arg-type]
    assert receiver.drain() == 0 and receiver.received == 0 and not handled
    assert sender.published == 0


def test_frames_are_handled_in_order(pair) -> None:
    """Frames put on the bus reach the handler in the order they were sent."""
    sender, receiver = pair
    got: list[int] = []
    receiver.subscribe(KEY, CameraImage, lambda m: got.append(m.frame_index))
    base = example(CameraImage, np.random.default_rng(2))
    for index in range(50):
        sender.bus.put(KEY, encode(base.model_copy(update={"frame_index": index})))
    receiver.drain()
    assert got == list(range(50))


def test_health_and_liveliness_on_the_memory_bus(pair) -> None:
    """Nodes are alive once ready, answer health queries, and vanish when closed."""
    sender, receiver = pair
    assert receiver.bus.alive(keys.alive("w", "*", "*"), 0.1) == [], "alive only once ready"
    sender.ready()
    receiver.ready()
    alive = receiver.bus.alive(keys.alive("w", "*", "*"), 0.1)
    assert alive == [keys.alive("w", "sim", "all"), keys.alive("w", "vision", "hoap1")]
    from schemas.health import ServiceHealth

    answers = sender.query(keys.health("w", "vision", "*"), ServiceHealth)
    assert [h.service for h in answers] == ["vision"]
    receiver.close()
    assert sender.bus.alive(keys.alive("w", "*", "*"), 0.1) == [keys.alive("w", "sim", "all")]
