"""An in-process bus with the zenoh bus's interface, for fast contract tests of service cores.

Delivery is synchronous: ``put`` calls every matching subscriber before it returns, so a test
can publish and immediately look at what a Node queued.
"""

from __future__ import annotations

import itertools
import threading
from dataclasses import dataclass, field

from schemas.keys import intersects
from services.runtime.bus import AliveCallback, Answer, SampleCallback


@dataclass
class _Entry:
    key: str
    target: object
    broker: MemoryBroker

    def undeclare(self) -> None:
        self.broker.remove(self)


@dataclass
class MemoryBroker:
    """What several MemoryBus 'sessions' share, like one zenoh network."""

    entries: dict[str, list[_Entry]] = field(
        default_factory=lambda: {"sub": [], "query": [], "token": [], "watch": []}
    )
    lock: threading.RLock = field(default_factory=threading.RLock)

    def add(self, kind: str, key: str, target: object) -> _Entry:
        entry = _Entry(key, target, self)
        with self.lock:
            self.entries[kind].append(entry)
        if kind == "token":
            self._announce(key, alive=True)
        return entry

    def remove(self, entry: _Entry) -> None:
        with self.lock:
            for kind, entries in self.entries.items():
                if entry in entries:
                    entries.remove(entry)
                    if kind == "token":
                        self._announce(entry.key, alive=False)

    def matching(self, kind: str, key: str) -> list[_Entry]:
        with self.lock:
            return [e for e in self.entries[kind] if intersects(e.key, key)]

    def _announce(self, key: str, alive: bool) -> None:
        for watcher in self.matching("watch", key):
            watcher.target(key, alive)  # type: ignore[operator]


class MemoryBus:
    """One session on a MemoryBroker; what it declared is undeclared by ``close``."""

    _ids = itertools.count()

    def __init__(self, broker: MemoryBroker | None = None) -> None:
        self.broker = broker or MemoryBroker()
        self._declared: list[_Entry] = []

    def _declare(self, kind: str, key: str, target: object) -> _Entry:
        entry = self.broker.add(kind, key, target)
        self._declared.append(entry)
        return entry

    def put(self, key: str, payload: bytes) -> None:
        for sub in self.broker.matching("sub", key):
            sub.target(key, bytes(payload))  # type: ignore[operator]

    def wanted(self, key: str) -> bool:
        return bool(self.broker.matching("sub", key))

    def subscribe(self, key: str, callback: SampleCallback) -> _Entry:
        return self._declare("sub", key, callback)

    def queryable(self, key: str, answer: Answer) -> _Entry:
        return self._declare("query", key, answer)

    def get(self, key: str, timeout_s: float) -> list[tuple[str, bytes]]:
        replies = []
        with self.broker.lock:
            queryables = [e for e in self.broker.entries["query"] if intersects(key, e.key)]
        for entry in queryables:
            payload = entry.target(key)  # type: ignore[operator]
            if payload is not None:
                replies.append((entry.key, payload))
        return replies

    def token(self, key: str) -> _Entry:
        return self._declare("token", key, None)

    def alive(self, pattern: str, timeout_s: float) -> list[str]:
        with self.broker.lock:
            return [e.key for e in self.broker.entries["token"] if intersects(pattern, e.key)]

    def watch_alive(self, pattern: str, callback: AliveCallback) -> _Entry:
        entry = self._declare("watch", pattern, callback)
        for key in self.alive(pattern, 0.0):
            callback(key, True)
        return entry

    def close(self) -> None:
        for entry in reversed(self._declared):
            entry.undeclare()
        self._declared.clear()
