"""A service's typed view of the bus: validation on both ends, counters, health, liveliness.

Every received sample is decoded in the transport's thread and, if valid, queued; the service's
own thread runs the handlers in arrival order (``spin``), so cores need no locks and, in
lockstep, no frame is lost or reordered. A payload that does not decode or validate is dropped,
counted and logged once per key and reason (DESIGN.md contract 3); an exception in a handler is
counted and logged, and the loop goes on.
"""

from __future__ import annotations

import logging
import os
import queue
import signal
import threading
import time
from collections import Counter
from collections.abc import Callable
from typing import Any, Generic, TypeVar

from schemas import keys
from schemas.base import Message
from schemas.codec import DecodeError, decode, encode
from schemas.commands import RobotDescription
from schemas.health import ServiceHealth
from services.runtime.bus import Bus

M = TypeVar("M", bound=Message)
log = logging.getLogger("visuomotor")


class Publisher(Generic[M]):
    """Publishes one model on one key; refuses anything that is not that model."""

    def __init__(self, node: Node, key: str, model: type[M]) -> None:
        self.node, self.key, self.model = node, key, model
        self._seq = 0

    def next_seq(self) -> int:
        """A fresh sequence number for the next message on this key."""
        self._seq += 1
        return self._seq

    def put(self, message: M) -> None:
        if type(message) is not self.model:
            raise TypeError(f"{self.key} carries {self.model.__name__}, not {type(message)}")
        self.node.bus.put(self.key, encode(message))
        self.node.published += 1


class Node:
    """One service instance on the bus: its subscriptions, publishers, queryables and token."""

    def __init__(
        self,
        bus: Bus,
        service: str,
        robot: str,
        world: str,
        clock: Callable[[], float] = time.monotonic,
    ) -> None:
        self.bus, self.service, self.robot, self.world = bus, service, robot, world
        self.clock = clock
        self.started_s = clock()
        self.received = self.published = self.dropped_invalid = self.handler_errors = 0
        self.last_error = ""
        self.dropped_by_key: Counter[str] = Counter()
        self._logged: set[tuple[str, str]] = set()
        self._inbox: queue.SimpleQueue[tuple[Callable[[Any], None], Message]] = queue.SimpleQueue()
        self.stop_event = threading.Event()
        bus.token(keys.alive(world, service, robot))
        self.serve(keys.health(world, service, robot), self.health)

    # -- receiving -------------------------------------------------------------------------
    def subscribe(self, key: str, model: type[M], handler: Callable[[M], None]) -> None:
        """Queue every valid ``model`` on ``key`` for ``handler``; drop and count the rest."""

        def on_sample(sample_key: str, payload: bytes) -> None:
            self.received += 1
            message = self.decode_or_drop(sample_key, payload, model)
            if message is not None:
                self._inbox.put((handler, message))

        self.bus.subscribe(key, on_sample)

    def decode_or_drop(self, key: str, payload: bytes, model: type[M]) -> M | None:
        """Decode ``payload``; on failure count it, log it once per key and reason, return None."""
        try:
            return decode(payload, model)
        except DecodeError as exc:
            self.dropped_invalid += 1
            self.dropped_by_key[key] += 1
            self._note_error(key, exc.kind, str(exc))
            return None

    def _note_error(self, key: str, kind: str, text: str) -> None:
        self.last_error = f"{key}: {text}"[:500]
        if (key, kind) not in self._logged:
            self._logged.add((key, kind))
            log.warning("[%s/%s] dropped on %s: %s", self.service, self.robot, key, text)

    def spin_once(self, timeout_s: float = 0.1) -> bool:
        """Run the next queued handler; False when nothing arrived within ``timeout_s``."""
        try:
            handler, message = self._inbox.get(timeout=timeout_s)
        except queue.Empty:
            return False
        try:
            handler(message)
        except Exception as exc:  # a bad message must not stop the service
            self.handler_errors += 1
            self._note_error(type(message).__name__, type(exc).__name__, repr(exc))
            log.debug("handler failed", exc_info=True)
        return True

    def drain(self) -> int:
        """Run every queued handler now (tests, and the sim between physics steps)."""
        count = 0
        while self.spin_once(timeout_s=0.0):
            count += 1
        return count

    def spin(self) -> None:
        """Run handlers until ``stop`` (or SIGINT/SIGTERM through ``install_signal_handlers``)."""
        while not self.stop_event.is_set():
            self.spin_once()

    def stop(self) -> None:
        self.stop_event.set()

    def install_signal_handlers(self) -> None:
        """Stop cleanly on SIGINT and SIGTERM (main thread only)."""
        for sig in (signal.SIGINT, signal.SIGTERM):
            signal.signal(sig, lambda *_: self.stop())

    # -- sending and asking ----------------------------------------------------------------
    def publisher(self, key: str, model: type[M]) -> Publisher[M]:
        return Publisher(self, key, model)

    def serve(self, key: str, answer: Callable[[], Message]) -> None:
        """Answer queries on ``key`` with ``answer()`` (called in the transport's thread)."""
        self.bus.queryable(key, lambda _key: encode(answer()))

    def query(self, key: str, model: type[M], timeout_s: float = 2.0) -> list[M]:
        """Ask every queryable on ``key``; invalid replies are dropped and counted."""
        replies = self.bus.get(key, timeout_s)
        decoded = (self.decode_or_drop(k, payload, model) for k, payload in replies)
        return [m for m in decoded if m is not None]

    def wait_for(self, key: str, model: type[M], deadline_s: float = 30.0) -> M:
        """Query ``key`` until something answers (a brain waits for its sim's description)."""
        end = self.clock() + deadline_s
        while not self.stop_event.is_set():
            replies = self.query(key, model, timeout_s=1.0)
            if replies:
                return replies[0]
            if self.clock() > end:
                break
            self.stop_event.wait(0.2)
        raise TimeoutError(f"nothing answered {key} within {deadline_s} s")

    def robot_description(self, deadline_s: float = 30.0) -> RobotDescription:
        """This robot's body as the sim describes it, the only way a brain knows it (contract 8)."""
        return self.wait_for(keys.description(self.world, self.robot), RobotDescription, deadline_s)

    # -- health and life cycle ---------------------------------------------------------------
    def health(self) -> ServiceHealth:
        return ServiceHealth(
            stamp_s=0.0,
            service=self.service,
            robot=self.robot,
            pid=os.getpid(),
            uptime_s=max(0.0, self.clock() - self.started_s),
            received=self.received,
            published=self.published,
            dropped_invalid=self.dropped_invalid,
            handler_errors=self.handler_errors,
            last_error=self.last_error,
            dropped_by_key=dict(self.dropped_by_key),
        )

    def close(self) -> None:
        """Undeclare everything (the transport tracks what was declared) and close it."""
        self.bus.close()

    def __enter__(self) -> Node:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
