"""The Bus interface over one zenoh session.

Every subscription's callback runs in zenoh's own receiving thread (``indirect=False``), so
samples reach the node in the order they arrived on the link, across keys: what one sender
published in order (the sim's ground truth before a primitive's status, a status before its
frames) is handled in that order. With zenoh-python's default, each subscription has its own
Python thread and samples of different keys race.

Publishers block rather than drop when the network or a subscriber falls behind, so a node's
lossless back-pressure (see ``services.runtime.node``) slows the sender instead of losing
frames. A sample larger than the codec's limit is not copied out of zenoh: the callback gets
an empty stand-in of the same length, which the node's decode refuses as too large, counts and
logs like any other bad payload.
"""

from __future__ import annotations

import logging
import os
from pathlib import Path

import zenoh

from schemas.codec import MAX_PAYLOAD_BYTES
from services.runtime import zenoh_config
from services.runtime.bus import AliveCallback, Answer, SampleCallback
from services.runtime.errors import UserError

log = logging.getLogger(__name__)


class OversizePayload(bytes):
    """An empty stand-in for a payload too large to copy; ``len`` is the payload's size."""

    def __new__(cls, size: int) -> OversizePayload:
        made = super().__new__(cls)
        made.size = size
        return made

    size: int

    def __len__(self) -> int:
        return self.size


def _payload(zbytes: zenoh.ZBytes) -> bytes:
    """The bytes of a sample or reply, or an OversizePayload if they exceed the codec's limit."""
    size = len(zbytes)
    return OversizePayload(size) if size > MAX_PAYLOAD_BYTES else zbytes.to_bytes()


class ZenohBus:
    """A zenoh session; every entity it declared is undeclared by ``close``."""

    def __init__(self, config: zenoh.Config) -> None:
        self.session = zenoh.open(config)
        self._publishers: dict[str, zenoh.Publisher] = {}
        self._declared: list[object] = []

    def _keep(self, entity: object) -> object:
        self._declared.append(entity)
        return entity

    def _publisher(self, key: str) -> zenoh.Publisher:
        publisher = self._publishers.get(key)
        if publisher is None:
            publisher = self.session.declare_publisher(
                key, congestion_control=zenoh.CongestionControl.BLOCK
            )
            self._publishers[key] = publisher
        return publisher

    def put(self, key: str, payload: bytes) -> None:
        self._publisher(key).put(payload)

    def wanted(self, key: str) -> bool:
        """Whether zenoh knows a subscriber of ``key``: without one, a put goes nowhere."""
        status = self._publisher(key).matching_status
        # zenoh-python 1.x returns a MatchingStatus (its stub says bool)
        return bool(getattr(status, "matching", status))

    def subscribe(self, key: str, callback: SampleCallback) -> zenoh.Subscriber:
        def on_sample(sample: zenoh.Sample) -> None:
            callback(str(sample.key_expr), _payload(sample.payload))

        handler = zenoh.handlers.Callback(on_sample, indirect=False)
        return self._keep(self.session.declare_subscriber(key, handler))  # type: ignore[return-value]

    def queryable(self, key: str, answer: Answer) -> zenoh.Queryable:
        def on_query(query: zenoh.Query) -> None:
            try:
                payload = answer(str(query.key_expr))
            except Exception:  # an answer must never kill zenoh's thread
                log.exception("queryable %s failed", key)
                return
            if payload is not None:
                query.reply(key, payload)

        return self._keep(self.session.declare_queryable(key, on_query))  # type: ignore[return-value]

    def get(self, key: str, timeout_s: float) -> list[tuple[str, bytes]]:
        replies = self.session.get(key, timeout=timeout_s)
        return [(str(r.ok.key_expr), _payload(r.ok.payload)) for r in replies if r.ok]

    def token(self, key: str) -> zenoh.LivelinessToken:
        return self._keep(self.session.liveliness().declare_token(key))  # type: ignore[return-value]

    def alive(self, pattern: str, timeout_s: float) -> list[str]:
        replies = self.session.liveliness().get(pattern, timeout=timeout_s)
        return sorted({str(r.ok.key_expr) for r in replies if r.ok})  # a router may echo ours

    def watch_alive(self, pattern: str, callback: AliveCallback) -> zenoh.Subscriber:
        def on_change(sample: zenoh.Sample) -> None:
            callback(str(sample.key_expr), sample.kind == zenoh.SampleKind.PUT)

        sub = self.session.liveliness().declare_subscriber(pattern, on_change, history=True)
        return self._keep(sub)  # type: ignore[return-value]

    def close(self) -> None:
        for entity in reversed([*self._declared, *self._publishers.values()]):
            try:
                entity.undeclare()  # type: ignore[attr-defined]
            except zenoh.ZError:
                log.debug("already undeclared: %r", entity)
        self._declared.clear()
        self._publishers.clear()
        self.session.close()


#: How long a command waits for the router it connects to.
CONNECT_MS = 5000


def client_bus(config: Path | None = None, connect_ms: int = CONNECT_MS) -> ZenohBus:
    """A bus on the router ``config`` reaches (else ``$VM_ZENOH_CONFIG``, else the loopback
    one); a :class:`UserError` naming the router when none answers within ``connect_ms``."""
    try:
        return ZenohBus(zenoh_config.load(config, connect_timeout_ms=connect_ms))
    except zenoh.ZError:
        where = config or os.environ.get(zenoh_config.CONFIG_ENV) or zenoh_config.endpoint()
        raise UserError(
            f"no zenoh router at {where} answered within {connect_ms / 1000:g} s; "
            "start the graph with `visuomotor up` (or point --zenoh-config at its router)"
        ) from None
