"""Round trip and throughput between two processes on loopback: raw bytes vs typed messages.

The typed path pays for what every service pays: pydantic validation and msgpack on both
sides. ``--secure`` instead measures the typed round trip through a plain router and through
a secure one (mutual TLS and access control, certificates made on the spot), interleaved, and
prints ``secure_over_plain``. Prints one JSON object as its last line.
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import threading
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np
import zenoh

from schemas import keys
from schemas.base import Message
from schemas.codec import decode, encode
from schemas.learning import ModuleRequest
from schemas.sensors import CameraImage
from services.runtime import zenoh_config
from services.runtime.zenoh_bus import ZenohBus

WORLD = "bench"
SIZES: dict[str, tuple[Callable[[str, str], str], type[Message]]] = {
    "64B": (keys.bench_small, ModuleRequest),
    "image": (keys.bench_image, CameraImage),
}


def _messages() -> dict[str, object]:
    image = np.random.default_rng(0).integers(0, 255, (120, 160, 3), dtype=np.uint8)
    return {
        "64B": ModuleRequest(robot="hoap1", module="approach", seq=1, stamp_s=1.5),
        "image": CameraImage(
            robot="hoap1", frame_index=1, command_seq=1, lens_id="fisheye", image=image
        ),
    }


def serve(config: zenoh.Config) -> None:
    """Echo pings as pongs: raw mode returns the bytes, typed mode decodes and re-encodes."""
    bus = ZenohBus(config)
    count = {"n": 0}

    for key_fn, model in SIZES.values():

        def typed(key: str, payload: bytes, key_fn=key_fn, model=model) -> None:
            bus.put(key_fn(WORLD, "pong"), encode(decode(payload, model)))

        def raw(key: str, payload: bytes, key_fn=key_fn) -> None:
            bus.put(key_fn(WORLD, "rawpong"), payload)

        bus.subscribe(key_fn(WORLD, "ping"), typed)
        bus.subscribe(key_fn(WORLD, "rawping"), raw)

    def flood(key: str, payload: bytes) -> None:
        request = decode(payload, ModuleRequest)
        count["n"] += 1
        if request.module == "stop":  # the end of the flood
            bus.put(
                keys.bench_small(WORLD, "floodack"),
                encode(ModuleRequest(robot="x", module="stop", seq=count["n"])),
            )
            count["n"] = 0

    bus.subscribe(keys.bench_small(WORLD, "flood"), flood)
    print("ready", flush=True)
    sys.stdin.read()  # until the parent closes the pipe
    bus.close()


class _Client:
    def __init__(self, config: zenoh.Config) -> None:
        self.bus = ZenohBus(config)
        self.reply = threading.Event()
        self.last: bytes = b""
        for key_fn, _ in SIZES.values():
            self.bus.subscribe(key_fn(WORLD, "pong"), self.on_reply)
            self.bus.subscribe(key_fn(WORLD, "rawpong"), self.on_reply)
        self.bus.subscribe(keys.bench_small(WORLD, "floodack"), self.on_reply)
        time.sleep(0.5)

    def on_reply(self, key: str, payload: bytes) -> None:
        self.last = payload
        self.reply.set()

    def round_trips(self, size: str, typed: bool, n: int) -> list[float]:
        key_fn, model = SIZES[size]
        message = _messages()[size]
        raw_payload = encode(message)  # type: ignore[arg-type]
        ping = key_fn(WORLD, "ping" if typed else "rawping")
        times = []
        for i in range(n + 50):
            self.reply.clear()
            start = time.perf_counter()
            if typed:
                self.bus.put(ping, encode(message))  # type: ignore[arg-type]
            else:
                self.bus.put(ping, raw_payload)
            if not self.reply.wait(2.0):
                raise TimeoutError(f"no pong for {size} typed={typed}")
            if typed:
                decode(self.last, model)
            if i >= 50:  # warm-up excluded
                times.append((time.perf_counter() - start) * 1e6)
        return times

    def flood(self, n: int) -> float:
        message = _messages()["64B"]
        key = keys.bench_small(WORLD, "flood")
        self.reply.clear()
        start = time.perf_counter()
        for _ in range(n - 1):
            self.bus.put(key, encode(message))  # type: ignore[arg-type]
        self.bus.put(key, encode(ModuleRequest(robot="x", module="stop")))
        if not self.reply.wait(30.0):
            raise TimeoutError("flood was not acknowledged")
        elapsed = time.perf_counter() - start
        received = decode(self.last, ModuleRequest).seq
        return received / elapsed


def _server(*args: str) -> subprocess.Popen[bytes]:
    server = subprocess.Popen(
        [sys.executable, __file__, *args],
        stdin=subprocess.PIPE,
        stdout=subprocess.PIPE,
        cwd=Path(__file__).resolve().parents[1],
    )
    assert server.stdout is not None and server.stdout.readline().strip() == b"ready"
    return server


def _stop(server: subprocess.Popen[bytes], client: _Client) -> None:
    client.bus.close()
    server.stdin.close()  # type: ignore[union-attr]
    server.wait(timeout=10)


def plain(round_trips: int, port: int) -> dict[str, object]:
    """Raw against typed, peer to peer."""
    endpoint = f"tcp/127.0.0.1:{port}"
    server = _server("--serve", endpoint)
    client = _Client(zenoh_config.peer_config([], [endpoint]))
    result: dict[str, dict[str, float]] = {
        "raw_rtt_us_p50": {},
        "typed_rtt_us_p50": {},
        "typed_over_raw": {},
        "typed_msgs_per_s": {},
    }
    try:
        for size in SIZES:
            # interleave raw and typed rounds so drift on a shared machine hits both alike
            raw, typed = [], []
            for _ in range(4):
                raw += client.round_trips(size, typed=False, n=round_trips // 4)
                typed += client.round_trips(size, typed=True, n=round_trips // 4)
            result["raw_rtt_us_p50"][size] = round(statistics.median(raw), 1)
            result["typed_rtt_us_p50"][size] = round(statistics.median(typed), 1)
            result["typed_over_raw"][size] = round(
                statistics.median(typed) / statistics.median(raw), 3
            )
        result["typed_msgs_per_s"]["64B"] = round(client.flood(50_000))
    finally:
        _stop(server, client)
    sizes = {s: len(encode(m)) for s, m in _messages().items()}  # type: ignore[arg-type]
    return {**result, "payload_bytes": sizes}


def secure(round_trips: int, port: int) -> dict[str, object]:
    """Typed round trips through a plain router and a secure one, side by side."""
    from orchestrator.secure import side_by_side

    with side_by_side((), port, port + 1) as routers:
        legs = {}
        for leg in ("plain", "secure"):
            text = json.dumps(routers.client(leg, "benchmark"))
            legs[leg] = (_server("--serve-config", text), _Client(routers.config(leg, "benchmark")))
        times: dict[str, dict[str, list[float]]] = {leg: {s: [] for s in SIZES} for leg in legs}
        try:
            for size in SIZES:
                for _ in range(4):  # interleaved, so drift hits both alike
                    for leg, (_, client) in legs.items():
                        times[leg][size] += client.round_trips(size, True, round_trips // 4)
        finally:
            for server, client in legs.values():
                _stop(server, client)
    p50 = {leg: {s: statistics.median(v) for s, v in found.items()} for leg, found in times.items()}
    return {
        "plain_rtt_us_p50": {s: round(v, 1) for s, v in p50["plain"].items()},
        "secure_rtt_us_p50": {s: round(v, 1) for s, v in p50["secure"].items()},
        "secure_over_plain": {s: round(p50["secure"][s] / p50["plain"][s], 3) for s in SIZES},
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--serve", metavar="ENDPOINT", help=argparse.SUPPRESS)
    parser.add_argument("--serve-config", metavar="JSON", help=argparse.SUPPRESS)
    parser.add_argument("--round-trips", type=int, default=2000)
    parser.add_argument("--port", type=int, default=17461)
    parser.add_argument("--secure", action="store_true", help="secure router against plain")
    args = parser.parse_args()
    if args.serve:
        serve(zenoh_config.peer_config([args.serve], []))
        return
    if args.serve_config:
        serve(zenoh.Config.from_json5(args.serve_config))
        return
    measure = secure if args.secure else plain
    print(json.dumps(measure(args.round_trips, args.port)))


if __name__ == "__main__":
    main()
