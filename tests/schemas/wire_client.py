"""A brain client built from an exported WIRE.md and JSON Schemas alone.

It imports no project module: only zenoh, msgpack, numpy, jsonschema and the standard library.
Keys, the client configuration and the model of each key are read from WIRE.md itself.
"""

from __future__ import annotations

import json
import queue
import re
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import jsonschema
import msgpack
import numpy as np
import zenoh

#: The modules this file may import (checked by the test).
ALLOWED_IMPORTS = frozenset(
    {"__future__", "dataclasses", "json", "queue", "re", "time", "pathlib", "typing"}
    | {"jsonschema", "msgpack", "numpy", "zenoh"}
)

# WIRE.md: an array's `data` is a msgpack bin where the schema says string/binary.
_CHECKER = jsonschema.Draft202012Validator.TYPE_CHECKER.redefine(
    "string", lambda _checker, value: isinstance(value, str | bytes)
)
_Validator = jsonschema.validators.extend(jsonschema.Draft202012Validator, type_checker=_CHECKER)


class Wire:
    """The rules a client reads from an exported folder: keys, models, config, schemas."""

    def __init__(self, folder: Path) -> None:
        self.folder = folder
        self.text = text = (folder / "WIRE.md").read_text()
        block = re.search(r"```json5\n(.*?)```", text, re.S)
        endpoint = re.search(r"listens on loopback at\s+`([^`]+)`", text)
        assert block and endpoint, "WIRE.md lacks the client configuration"
        self.client_json5, self.default_endpoint = block.group(1), endpoint.group(1)
        self.keys: dict[str, tuple[str, str]] = {
            m.group(1): (m.group(2), m.group(3))
            for m in re.finditer(r"^\| (\w+) \| `([^`]+)` \| (\w+) \|", text, re.M)
        }
        alive = re.search(r"liveliness token\*\* on `([^`]+)`", text)
        assert alive, "WIRE.md lacks the liveliness token key"
        self.keys["alive"] = (alive.group(1), "")
        self._validators: dict[str, Any] = {}

    def key(self, name: str, **chunks: str) -> str:
        """The concrete key of the family ``name``, its ``<chunk>`` placeholders filled."""
        key = self.keys[name][0]
        for chunk, value in chunks.items():
            key = key.replace(f"<{chunk}>", value)
        assert "<" not in key, f"{key} has an unfilled chunk"
        return key

    def config(self, endpoint: str, timeout_ms: int | None = None) -> zenoh.Config:
        """WIRE.md's client configuration, with the router at ``endpoint`` (and another
        connect ``timeout_ms``, when given)."""
        text = self.client_json5.replace(self.default_endpoint, endpoint)
        if timeout_ms is not None:
            text = re.sub(r"timeout_ms: -?\d+", f"timeout_ms: {timeout_ms}", text)
        return zenoh.Config.from_json5(text)

    def one_robot_sim(self, robot: str, world: str) -> list[str]:
        """The options of WIRE.md's command (``python -m sim ...``) that starts a sim of
        ``robot`` alone, in ``world``."""
        block = re.search(r"```sh\n(.*?)```", self.text, re.S)
        assert block, "WIRE.md lacks the sim commands"
        line = next(x for x in block.group(1).splitlines() if f"# one robot: {robot} " in x)
        args = line.split("#")[0].split()
        assert args[:3] == ["python", "-m", "sim"] and "--world" in args, line
        args[args.index("--world") + 1] = world
        return args[3:]

    def proprio_period_s(self, spec: str) -> float:
        """The proprioception period WIRE.md gives for the body ``spec``."""
        found = re.search(rf"(\d+(?:\.\d+)?) s for [^;]*`{spec}`", self.text)
        assert found, f"WIRE.md gives no proprioception period for {spec}"
        return float(found.group(1))

    def decode(self, name: str, payload: bytes) -> dict[str, Any]:
        """Unpack a payload of key family ``name`` and validate it against its model's schema."""
        message = msgpack.unpackb(payload, raw=False)
        self.validate(self.keys[name][1], message)
        return dict(message)

    def encode(self, name: str, message: dict[str, Any]) -> bytes:
        """Validate ``message`` against key family ``name``'s schema and pack it."""
        self.validate(self.keys[name][1], message)
        return bytes(msgpack.packb(message, use_bin_type=True))

    def validate(self, model: str, message: Any) -> None:
        """Raise jsonschema.ValidationError unless ``message`` fits ``<model>.schema.json``."""
        if model not in self._validators:
            schema = json.loads((self.folder / f"{model}.schema.json").read_text())
            self._validators[model] = _Validator(schema)
        self._validators[model].validate(message)


def array(wire_map: dict[str, Any]) -> np.ndarray:
    """An array from its wire map: dtype, shape, little-endian C-order bytes."""
    assert set(wire_map) == {"dtype", "shape", "data"}
    return np.frombuffer(wire_map["data"], dtype=wire_map["dtype"]).reshape(wire_map["shape"])


@dataclass
class Answers:
    """What came for one command, each in arrival order."""

    statuses: list[dict[str, Any]] = field(default_factory=list)
    frames: list[dict[str, Any]] = field(default_factory=list)
    proprio: list[dict[str, Any]] = field(default_factory=list)

    @property
    def states(self) -> list[str]:
        return [s["state"] for s in self.statuses]


class Brain:
    """A brain of one robot: description, camera, proprioception and statuses in, commands
    out. With no ``service`` it declares no token: it only watches."""

    def __init__(
        self, wire: Wire, endpoint: str, world: str, robot: str, service: str | None
    ) -> None:
        self.wire, self.world, self.robot = wire, world, robot
        self.inbox: queue.Queue[tuple[str, dict[str, Any]]] = queue.Queue()
        self.session = zenoh.open(wire.config(endpoint))
        self._declared: list[Any] = []
        for name in ("camera", "proprio", "primitive_status"):
            self._subscribe(name)
        if service is not None:
            # Declared after the subscriptions, so nothing the brain needs is missed.
            alive = wire.key("alive", world=world, service=service, robot=robot)
            self._declared.append(self.session.liveliness().declare_token(alive))

    def _subscribe(self, name: str) -> None:
        def on_sample(sample: zenoh.Sample) -> None:
            self.inbox.put((name, self.wire.decode(name, sample.payload.to_bytes())))

        key = self.wire.key(name, world=self.world, robot=self.robot)
        # One callback thread for every key, so samples are handled in arrival order.
        handler = zenoh.handlers.Callback(on_sample, indirect=False)
        self._declared.append(self.session.declare_subscriber(key, handler))

    def description(self, deadline_s: float) -> dict[str, Any]:
        """Query the robot's description until the sim answers."""
        key = self.wire.key("description", world=self.world, robot=self.robot)
        end = time.monotonic() + deadline_s
        while time.monotonic() < end:
            for reply in self.session.get(key, timeout=1.0):
                if reply.ok is not None:
                    return self.wire.decode("description", reply.ok.payload.to_bytes())
            time.sleep(0.2)
        raise TimeoutError(f"nothing answered {key}")

    def command(
        self, seq: int, primitive: str, params: dict[str, float], stamp_s: float = 0.0
    ) -> None:
        """Send one PrimitiveCommand, encoded by hand."""
        message = {
            "schema_version": 1,
            "seq": seq,
            "stamp_s": stamp_s,
            "robot": self.robot,
            "primitive": primitive,
            "params": params,
        }
        key = self.wire.key("cmd", world=self.world, robot=self.robot)
        self.session.put(key, self.wire.encode("cmd", message))

    def until_ended(self, seq: int, deadline_s: float) -> Answers:
        """What came for command ``seq``, up to the status ending it."""
        got = Answers()
        lists = {"camera": got.frames, "proprio": got.proprio, "primitive_status": got.statuses}
        end = time.monotonic() + deadline_s
        while time.monotonic() < end:
            try:
                name, message = self.inbox.get(timeout=0.2)
            except queue.Empty:
                continue
            if message["command_seq"] != seq:
                raise AssertionError(f"{name} of command {message['command_seq']}, not {seq}")
            lists[name].append(message)
            if name == "primitive_status" and message["state"] not in ("queued", "running"):
                return got
        raise TimeoutError(f"command {seq} did not end; statuses {got.statuses}")

    def close(self) -> None:
        """Undeclare the token and subscriptions, then close the session."""
        for entity in reversed(self._declared):
            entity.undeclare()
        self.session.close()
