"""Record the bus into an MCAP file: one channel per key, msgpack payloads as sent.

Each channel's schema is the JSON Schema of the key's model (from the topic table, the same
schemas ``visuomotor schemas export`` writes), so any MCAP tool can list and decode a
recording without this code. A message's ``log_time`` is when the recorder received it (ns,
never going back, so a reader in log-time order keeps the arrival order) and its
``publish_time`` is the message's sim stamp ``stamp_s`` in ns; ``sequence`` numbers the
messages of the file in arrival order.

A robot's description is served by a queryable, not published; :class:`BusRecording` asks
the sim for the description of every robot it has seen a key of and stores the reply as a
message on ``robot/<rid>/description``, so a replay can build that robot's brain from the
file alone (:mod:`orchestrator.replay`).

A sample that does not decode as its key's model, or whose key is in no topic, is counted and
skipped (one warning per key and reason); the recorder goes on.
"""

from __future__ import annotations

import json
import logging
import threading
import time
from collections import Counter
from pathlib import Path
from types import TracebackType

from mcap.well_known import MessageEncoding, SchemaEncoding
from mcap.writer import Writer

from schemas import keys
from schemas.base import Message
from schemas.codec import DecodeError, decode
from schemas.topics import topic_for_key
from services.runtime.bus import Bus

log = logging.getLogger("visuomotor.record")

#: The MCAP profile of a visuomotor recording (msgpack messages, JSON Schema schemas).
PROFILE = "visuomotor"


def robot_of(key: str) -> tuple[str, str] | None:
    """(world, robot) of a key under ``vm/<world>/robot/<robot>/``, else None."""
    chunks = key.split("/")
    if len(chunks) > 3 and chunks[0] == keys.ROOT and chunks[2] == "robot":
        return chunks[1], chunks[3]
    return None


class Recorder:
    """Writes bus samples to an MCAP file; thread-safe, so a transport thread may feed it."""

    def __init__(self, path: Path) -> None:
        self.path = path
        self._file = path.open("wb")
        self._writer = Writer(self._file)
        self._writer.start(profile=PROFILE, library="visuomotor")
        self._schemas: dict[type[Message], int] = {}
        self._channels: dict[str, int] = {}
        self._lock = threading.Lock()
        self._last_ns = 0
        self._logged: set[tuple[str, str]] = set()
        self.written: Counter[str] = Counter()
        self.skipped: Counter[str] = Counter()
        self.robots: set[tuple[str, str]] = set()

    def on_sample(self, key: str, payload: bytes, log_time_ns: int | None = None) -> None:
        """Write one sample received on ``key`` (now, unless ``log_time_ns`` says when), or
        count it in ``skipped``."""
        topic = topic_for_key(key)
        try:
            if topic is None:
                raise DecodeError("unknown_key", "no topic in schemas/topics.py matches")
            message = decode(payload, topic.model)
        except DecodeError as exc:
            self._skip(key, exc)
            return
        received_ns = time.time_ns() if log_time_ns is None else log_time_ns
        with self._lock:
            self._last_ns = max(self._last_ns, received_ns)
            self._writer.add_message(
                self._channel(key, topic.model),
                log_time=self._last_ns,
                data=bytes(payload),
                publish_time=round(message.stamp_s * 1e9),
                sequence=sum(self.written.values()),
            )
            self.written[key] += 1
            found = robot_of(key)
            if found is not None:
                self.robots.add(found)

    def _skip(self, key: str, exc: DecodeError) -> None:
        with self._lock:
            self.skipped[key] += 1
            if (key, exc.kind) not in self._logged:
                self._logged.add((key, exc.kind))
                log.warning("record: skipped a sample on %s: %s", key, exc)

    def _channel(self, key: str, model: type[Message]) -> int:
        if key not in self._channels:
            if model not in self._schemas:
                schema = json.dumps(model.model_json_schema()).encode()
                self._schemas[model] = self._writer.register_schema(
                    model.__name__, SchemaEncoding.JSONSchema, schema
                )
            self._channels[key] = self._writer.register_channel(
                key, MessageEncoding.MessagePack, self._schemas[model]
            )
        return self._channels[key]

    def close(self) -> None:
        """Write the MCAP summary and close the file."""
        with self._lock:
            if not self._file.closed:
                self._writer.finish()
                self._file.close()

    def __enter__(self) -> Recorder:
        return self

    def __exit__(
        self, kind: type[BaseException] | None, exc: BaseException | None, tb: TracebackType | None
    ) -> None:
        self.close()


class BusRecording:
    """A Recorder fed by a bus (zenoh or in-memory): every key of ``world``, plus the
    description of each robot seen, asked for by :meth:`describe`.

    Descriptions are asked for outside the transport's callbacks (a zenoh query from inside
    zenoh's receiving thread could wait on itself): the caller's loop calls ``describe``, and
    ``close`` does once more before it stops listening.
    """

    def __init__(self, recorder: Recorder, bus: Bus, world: str = "*") -> None:
        self.recorder, self.bus = recorder, bus
        self._described: set[tuple[str, str]] = set()
        self._subscription = bus.subscribe(keys.everything(world), recorder.on_sample)

    def describe(self, timeout_s: float = 1.0) -> None:
        """Store the description of every robot seen and not described yet."""
        for world, robot in sorted(self.recorder.robots - self._described):
            key = keys.description(world, robot)
            for _, payload in self.bus.get(key, timeout_s)[:1]:
                self.recorder.on_sample(key, payload)
            if self.recorder.written[key]:
                self._described.add((world, robot))

    def close(self) -> None:
        """Describe the robots still undescribed, then stop listening (the file stays open)."""
        self.describe()
        self._subscription.undeclare()
