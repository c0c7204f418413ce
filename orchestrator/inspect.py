"""What `visuomotor topics`, `echo` and `health` show: live keys, decoded messages, counters."""

from __future__ import annotations

import threading
import time
from collections import defaultdict
from collections.abc import Iterator
from dataclasses import dataclass

import numpy as np
from pydantic import BaseModel

from schemas import keys
from schemas.codec import DecodeError, decode
from schemas.health import ServiceHealth
from schemas.topics import topic_for_key
from services.runtime.bus import Bus


@dataclass
class KeyRate:
    """Traffic seen on one key."""

    key: str
    model: str
    messages: int
    bytes: int
    hz: float


class RateMeter:
    """Counts messages and bytes per key under a pattern, like `ros2 topic hz`."""

    def __init__(self, bus: Bus, pattern: str) -> None:
        self._counts: dict[str, list[int]] = defaultdict(lambda: [0, 0])
        self._lock = threading.Lock()
        self._started = time.monotonic()
        bus.subscribe(pattern, self._on_sample)

    def _on_sample(self, key: str, payload: bytes) -> None:
        with self._lock:
            entry = self._counts[key]
            entry[0] += 1
            entry[1] += len(payload)

    def rates(self) -> list[KeyRate]:
        elapsed = max(time.monotonic() - self._started, 1e-6)
        with self._lock:
            items = sorted(self._counts.items())
        rows = []
        for key, (count, size) in items:
            topic = topic_for_key(key)
            rows.append(
                KeyRate(key, topic.model.__name__ if topic else "?", count, size, count / elapsed)
            )
        return rows


def summarize(value: object) -> object:
    """A printable view of a message: arrays become 'uint8[120, 160, 3]' plus a few numbers."""
    if isinstance(value, BaseModel):
        return {name: summarize(getattr(value, name)) for name in type(value).model_fields}
    if isinstance(value, np.ndarray):
        head = np.round(value.ravel()[:4].astype(float), 3).tolist() if value.size else []
        return f"{value.dtype}{list(value.shape)} {head}{'…' if value.size > 4 else ''}"
    if isinstance(value, list | tuple):
        return [summarize(v) for v in value]
    if isinstance(value, dict):
        return {k: summarize(v) for k, v in value.items()}
    return value


def decode_any(key: str, payload: bytes) -> BaseModel | str:
    """Decode a payload by its key's model from the topic table, or say why not."""
    topic = topic_for_key(key)
    if topic is None:
        return f"<{len(payload)} bytes on a key outside the topic table>"
    try:
        return decode(payload, topic.model)
    except DecodeError as exc:
        return f"<invalid {topic.model.__name__}: {exc}>"


def healths(bus: Bus, world: str, timeout_s: float = 2.0) -> Iterator[ServiceHealth | str]:
    """Health of every live service in ``world`` (a string where the reply was bad)."""
    for key, payload in bus.get(keys.health(world, "*", "*"), timeout_s):
        try:
            yield decode(payload, ServiceHealth)
        except DecodeError as exc:
            yield f"{key}: {exc}"
