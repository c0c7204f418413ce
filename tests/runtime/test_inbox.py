"""The node's inbox: one FIFO in arrival order, bounded per subscription; lossless keys hold
their sender back, lossy keys drop and count what does not fit."""

from __future__ import annotations

import logging
import threading
import time

import pytest

from schemas import keys
from schemas.learning import ModuleRequest
from services.runtime import MemoryBroker, MemoryBus, Node

BACKLOG = 4
REQUESTS = keys.module_request("w", "r")
OTHER = keys.module_request("w", "other")


@pytest.fixture
def pair() -> tuple[Node, Node]:
    broker = MemoryBroker()
    sender = Node(MemoryBus(broker), "sim", "all", "w")
    return sender, Node(MemoryBus(broker), "selector", "r", "w", backlog=BACKLOG)


def _put(sender: Node, key: str, index: int) -> None:
    """Send request number ``index`` (carried in its trial field)."""
    sender.publisher(key, ModuleRequest).put(
        ModuleRequest(robot="r", module="approach", trial=index)
    )


def test_a_lossy_key_drops_and_counts_past_its_backlog(pair, caplog) -> None:
    sender, receiver = pair
    got: list[int] = []
    receiver.subscribe(REQUESTS, ModuleRequest, lambda m: got.append(m.trial), lossless=False)
    with caplog.at_level(logging.WARNING, logger="visuomotor"):
        for seq in range(10):
            _put(sender, REQUESTS, seq)
    receiver.drain()
    assert got == list(range(BACKLOG))
    assert receiver.dropped_backlog == 10 - BACKLOG and receiver.dropped_invalid == 0
    assert receiver.health().dropped_by_key == {REQUESTS: 10 - BACKLOG}
    assert len([r for r in caplog.records if "backlog full" in r.getMessage()]) == 1


def test_a_lossless_key_holds_its_sender_back_and_loses_nothing(pair) -> None:
    sender, receiver = pair
    got: list[tuple[str, int]] = []
    for key in (REQUESTS, OTHER):
        receiver.subscribe(key, ModuleRequest, lambda m, key=key: got.append((key, m.trial)))
    sent = [(REQUESTS if seq % 3 else OTHER, seq) for seq in range(40)]

    def flood() -> None:
        for key, seq in sent:
            _put(sender, key, seq)

    thread = threading.Thread(target=flood)
    thread.start()
    time.sleep(0.3)
    assert thread.is_alive(), "the sender was not held back"
    while thread.is_alive() or receiver.drain():
        receiver.spin_once(0.01)
    assert got == sent  # arrival order across keys, nothing dropped
    assert receiver.dropped_backlog == 0 and not receiver.dropped_by_key


def test_the_consumer_thread_never_waits_for_itself(pair) -> None:
    """The in-memory bus delivers in the publisher's thread; when that thread also drains
    (the in-process graph), the backlog may overflow but nothing blocks or is lost."""
    sender, receiver = pair
    got: list[int] = []
    receiver.subscribe(REQUESTS, ModuleRequest, lambda m: got.append(m.trial))
    for seq in range(3 * BACKLOG):
        _put(sender, REQUESTS, seq)
    assert receiver.drain() == 3 * BACKLOG and got == list(range(3 * BACKLOG))


def test_closing_releases_a_held_sender(pair) -> None:
    sender, receiver = pair
    receiver.subscribe(REQUESTS, ModuleRequest, lambda m: None)

    def flood() -> None:
        for s in range(99):
            _put(sender, REQUESTS, s)

    thread = threading.Thread(target=flood)
    thread.start()
    time.sleep(0.2)
    receiver.close()
    thread.join(timeout=2.0)
    assert not thread.is_alive()


def test_a_subscription_declares_its_own_depth_and_can_be_closed(pair) -> None:
    """A lossy subscription of depth 2 keeps the first two of five; once closed it receives,
    and decodes, nothing, while the node's other subscriptions go on."""
    sender, receiver = pair
    got: list[int] = []
    other: list[int] = []
    shallow = receiver.subscribe(
        REQUESTS, ModuleRequest, lambda m: got.append(m.trial), lossless=False, depth=2
    )
    receiver.subscribe(OTHER, ModuleRequest, lambda m: other.append(m.trial))
    for seq in range(5):
        _put(sender, REQUESTS, seq)
    receiver.drain()
    assert got == [0, 1] and receiver.dropped_by_key[REQUESTS] == 3
    shallow.close()
    received = receiver.received
    _put(sender, REQUESTS, 9)
    _put(sender, OTHER, 7)
    receiver.drain()
    assert got == [0, 1] and other == [7] and receiver.received == received + 1
    shallow.close()  # closing twice is harmless
