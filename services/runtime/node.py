"""A service's typed view of the bus: validation on both ends, counters, health, liveliness.

Every received sample is decoded in the transport's thread and, if valid, queued; the service's
own thread runs the handlers in arrival order (``spin``), so cores need no locks and, in
lockstep, no frame is lost or reordered. A payload that does not decode or validate is dropped,
counted and logged once per key and reason (contract 3); an exception in a handler is
counted and logged, and the loop goes on.

The inbox is one FIFO (arrival order across keys is what lockstep relies on) bounded per
subscription: at most ``backlog`` messages of one subscription wait at a time. When a lossless
subscription (the default: sensors, statuses, cues, tasks, acks) is full, the transport's
callback waits for the service to catch up, so a flood slows its sender (zenoh publishers
block rather than drop, see ``ZenohBus``) and nothing is lost; a lossy subscription drops the
newcomer and counts it in ``dropped_by_key``. Memory stays bounded either way. The one thread
that may not wait is the one running the handlers (the in-memory bus delivers in the
publisher's thread, and the in-process graph publishes and drains in one thread): it queues
past the bound instead of waiting for itself.
"""

from __future__ import annotations

import logging
import os
import signal
import threading
import time
from collections import Counter, deque
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Generic, TypeVar

from schemas import keys
from schemas.base import Message
from schemas.codec import DecodeError, decode, encode
from schemas.commands import RobotDescription
from schemas.health import ServiceHealth
from services.runtime.bus import Bus, Handle

M = TypeVar("M", bound=Message)
log = logging.getLogger("visuomotor")

#: Messages of one subscription that may wait in a node's inbox (about 15 MB of camera frames).
DEFAULT_BACKLOG = 256

_Handler = Callable[[Any], None]


class _Inbox:
    """One FIFO in arrival order, with a bound on how many messages of one subscription wait."""

    def __init__(self, backlog: int, stop: threading.Event) -> None:
        self.backlog, self._stop = backlog, stop
        self._queue: deque[tuple[str, _Handler, Message]] = deque()
        self._waiting: Counter[str] = Counter()
        self._ready = threading.Condition()
        self._consumer = threading.get_ident()  # services build their node where they spin it

    def put(
        self,
        subscription: str,
        handler: _Handler,
        message: Message,
        lossless: bool,
        depth: int,
    ) -> bool:
        """Queue ``message``; False when a lossy subscription is full and it was not queued.

        A subscription is full with ``depth`` of its messages waiting. A full lossless
        subscription waits (polling, so ``stop`` from a signal handler, which cannot notify,
        still releases it) unless the caller is the consumer thread itself.
        """
        with self._ready:
            while self._waiting[subscription] >= depth:
                if not lossless:
                    return False
                if self._stop.is_set() or threading.get_ident() == self._consumer:
                    break
                self._ready.wait(0.1)
            self._waiting[subscription] += 1
            self._queue.append((subscription, handler, message))
            self._ready.notify_all()
            return True

    def get(self, timeout_s: float) -> tuple[_Handler, Message] | None:
        """The oldest message and its handler, or None when nothing came within ``timeout_s``."""
        with self._ready:
            self._consumer = threading.get_ident()
            if not self._queue and timeout_s > 0:
                self._ready.wait(timeout_s)
            if not self._queue:
                return None
            subscription, handler, message = self._queue.popleft()
            self._waiting[subscription] -= 1
            self._ready.notify_all()
            return handler, message


@dataclass(frozen=True)
class Salvage:
    """What a subscription makes of a payload it dropped: ``read`` (in the transport's thread)
    returns a message for ``handler``, queued in arrival order like any other, or None."""

    read: Callable[[str, bytes], Message | None]
    handler: Callable[[Any], None]


class Subscription:
    """One subscription of a node, which its owner may close before the node (a consumer that
    wants a few frames stops receiving, and decoding, the rest)."""

    def __init__(self) -> None:
        self.handle: Handle | None = None
        """The transport's subscriber, once declared."""
        self.closed = False

    def close(self) -> None:
        """Undeclare it; a sample already on its way is dropped on arrival."""
        if not self.closed and self.handle is not None:
            self.handle.undeclare()
        self.closed = True


class Publisher(Generic[M]):
    """Publishes one model on one key; refuses anything that is not that model."""

    def __init__(self, node: Node, key: str, model: type[M]) -> None:
        self.node, self.key, self.model = node, key, model
        self._seq = 0

    def next_seq(self) -> int:
        """A fresh sequence number for the next message on this key."""
        self._seq += 1
        return self._seq

    def put(self, message: M) -> M:
        """Send ``message``, its unset ``seq`` and ``stamp_s`` filled in; return what was sent.

        The stamp is the sim time of the newest message the node has handled, so an output
        carries the time of the input that caused it.
        """
        if type(message) is not self.model:
            raise TypeError(f"{self.key} carries {self.model.__name__}, not {type(message)}")
        fill: dict[str, float | int] = {}
        if message.seq == 0:
            fill["seq"] = self.next_seq()
        if message.stamp_s == 0.0:
            fill["stamp_s"] = self.node.sim_time_s
        sent = message.model_copy(update=fill) if fill else message
        self.node.bus.put(self.key, encode(sent))
        self.node.published += 1
        return sent


class Node:
    """One service instance on the bus: its subscriptions, publishers, queryables and token."""

    def __init__(
        self,
        bus: Bus,
        service: str,
        robot: str,
        world: str,
        clock: Callable[[], float] = time.monotonic,
        backlog: int = DEFAULT_BACKLOG,
    ) -> None:
        self.bus, self.service, self.robot, self.world = bus, service, robot, world
        self.clock = clock
        self.started_s = clock()
        self.sim_time_s = 0.0
        """The newest sim time among the messages handled so far (stamps what it sends)."""
        self.received = self.published = self.dropped_invalid = self.handler_errors = 0
        self.dropped_backlog = 0
        self.last_error = ""
        self.dropped_by_key: Counter[str] = Counter()
        self._logged: set[tuple[str, str]] = set()
        self.stop_event = threading.Event()
        self._inbox = _Inbox(backlog, self.stop_event)
        self._token: object | None = None
        self.after_error: Callable[[], None] | None = None
        """Called after a handler raised (a brain sends its next command from it)."""
        self.serve(keys.health(world, service, robot), self.health)

    # -- receiving -------------------------------------------------------------------------
    def subscribe(
        self,
        key: str,
        model: type[M],
        handler: Callable[[M], None],
        lossless: bool = True,
        salvage: Salvage | None = None,
        depth: int | None = None,
    ) -> Subscription:
        """Queue every valid ``model`` on ``key`` for ``handler``; drop and count the rest.

        ``lossless`` subscriptions hold their sender back when ``depth`` (else the node's
        backlog) of their messages wait; others drop what does not fit (see the module's
        docstring). A dropped payload still goes to ``salvage``, if given, so that its sender
        can be answered. The subscription lasts until it, or the node, is closed.
        """

        subscription = Subscription()
        limit = depth or self._inbox.backlog

        def on_sample(sample_key: str, payload: bytes) -> None:
            if subscription.closed:
                return
            self.received += 1
            message: Message | None = self.decode_or_drop(sample_key, payload, model)
            target: Callable[[Any], None] = handler
            if message is None and salvage is not None:
                message, target = salvage.read(sample_key, payload), salvage.handler
            if message is not None and not self._inbox.put(key, target, message, lossless, limit):
                self.dropped_backlog += 1
                self.dropped_by_key[sample_key] += 1
                self._note_error(sample_key, "backlog_full", f"backlog full, {limit} messages wait")

        subscription.handle = self.bus.subscribe(key, on_sample)
        return subscription

    def decode_or_drop(self, key: str, payload: bytes, model: type[M]) -> M | None:
        """Decode ``payload``; on failure, or when it names another robot than this node's own
        key does, count it, log it once per key and reason, return None."""
        try:
            message = decode(payload, model)
        except DecodeError as exc:
            self._drop(key, exc.kind, str(exc))
            return None
        named = getattr(message, "robot", None)
        if keys.robot_of(key) == self.robot and named is not None and named != self.robot:
            self._drop(key, "other_robot", f"a {model.__name__} of {named} on {self.robot}'s key")
            return None
        return message

    def _drop(self, key: str, kind: str, text: str) -> None:
        self.dropped_invalid += 1
        self.dropped_by_key[key] += 1
        self._note_error(key, kind, text)

    def _note_error(self, key: str, kind: str, text: str) -> None:
        self.last_error = f"{key}: {text}"[:500]
        if (key, kind) not in self._logged:
            self._logged.add((key, kind))
            log.warning("[%s/%s] dropped on %s: %s", self.service, self.robot, key, text)

    def spin_once(self, timeout_s: float = 0.1) -> bool:
        """Run the next queued handler; False when nothing arrived within ``timeout_s``."""
        queued = self._inbox.get(timeout_s)
        if queued is None:
            return False
        handler, message = queued
        self.sim_time_s = max(self.sim_time_s, message.stamp_s)
        try:
            handler(message)
        except Exception as exc:  # a bad message must not stop the service
            self.handler_errors += 1
            self._note_error(type(message).__name__, type(exc).__name__, repr(exc))
            log.debug("handler failed", exc_info=True)
            if self.after_error is not None:
                self.after_error()
        return True

    def drain(self) -> int:
        """Run every queued handler now (tests, and the sim between physics steps)."""
        count = 0
        while self.spin_once(timeout_s=0.0):
            count += 1
        return count

    def ready(self) -> None:
        """Declare the liveliness token, once the service has subscribed to all it needs.

        Readiness probes and the experimenter wait for this token, so a service declared alive
        before its subscriptions could miss the first frames or the first task of a run.
        """
        if self._token is None:
            self._token = self.bus.token(keys.alive(self.world, self.service, self.robot))

    def spin(self, idle: Callable[[], None] | None = None) -> None:
        """Declare the service ready, then run handlers until ``stop`` (or SIGINT/SIGTERM
        through ``install_signal_handlers``); ``idle`` runs whenever nothing came for 0.1 s."""
        self.ready()
        while not self.stop_event.is_set():
            if not self.spin_once() and idle is not None:
                idle()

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
        """Stop, so no transport callback waits on the inbox, then undeclare everything (the
        transport tracks what was declared) and close it."""
        self.stop()
        self.bus.close()

    def __enter__(self) -> Node:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
