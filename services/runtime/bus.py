"""The untyped transport a Node runs on: zenoh in production, an in-memory broker in tests."""

from __future__ import annotations

from collections.abc import Callable
from typing import Protocol

#: (key, payload) for a sample; liveliness callbacks get (key, alive).
SampleCallback = Callable[[str, bytes], None]
AliveCallback = Callable[[str, bool], None]
#: A queryable's answer: the payload to reply with for the given query key, or None.
Answer = Callable[[str], bytes | None]


class Handle(Protocol):
    """Something declared on the bus that must be undeclared when its owner stops."""

    def undeclare(self) -> None: ...


class Bus(Protocol):
    """Publish/subscribe, queries and liveliness over raw bytes."""

    def put(self, key: str, payload: bytes) -> None: ...

    def wanted(self, key: str) -> bool:
        """True when a subscriber matches ``key`` (what nobody reads need not be made)."""
        ...

    def subscribe(self, key: str, callback: SampleCallback) -> Handle: ...

    def queryable(self, key: str, answer: Answer) -> Handle: ...

    def get(self, key: str, timeout_s: float) -> list[tuple[str, bytes]]: ...

    def token(self, key: str) -> Handle: ...

    def alive(self, pattern: str, timeout_s: float) -> list[str]: ...

    def watch_alive(self, pattern: str, callback: AliveCallback) -> Handle: ...

    def close(self) -> None: ...
