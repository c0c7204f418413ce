"""Two real processes on loopback, no router: typed messages, liveliness, health, clean stop."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

from schemas import keys
from schemas.codec import encode
from schemas.health import ServiceHealth
from schemas.learning import BehaviorState, ModuleRequest
from services.runtime import Node, ZenohBus, zenoh_config

pytestmark = pytest.mark.zenoh
ROOT = Path(__file__).resolve().parents[2]


def _wait(condition, timeout_s: float = 10.0) -> bool:
    end = time.monotonic() + timeout_s
    while time.monotonic() < end:
        if condition():
            return True
        time.sleep(0.05)
    return False


def test_typed_exchange_liveliness_and_health(free_port: int) -> None:
    endpoint = f"tcp/127.0.0.1:{free_port}"
    child = subprocess.Popen(
        [sys.executable, "-m", "tests.runtime.echo_service", endpoint],
        cwd=ROOT,
        start_new_session=True,
    )
    node = Node(ZenohBus(zenoh_config.peer_config([], [endpoint])), "orchestrator", "x", "t")
    changes: list[tuple[str, bool]] = []
    lock = threading.Lock()

    def on_alive(key: str, alive: bool) -> None:
        with lock:
            changes.append((key, alive))

    try:
        token = keys.alive("t", "behavior", "hoap1")
        assert _wait(lambda: node.bus.alive(token, 0.5) == [token], 20.0), "child never came up"
        node.bus.watch_alive(keys.alive("t", "*", "*"), on_alive)
        replies: list[BehaviorState] = []
        node.subscribe(keys.behavior_state("t", "hoap1"), BehaviorState, replies.append)
        requests = node.publisher(keys.module_request("t", "hoap1"), ModuleRequest)
        node.bus.put(keys.module_request("t", "hoap1"), b"\x00garbage")
        for seq in range(1, 6):
            requests.put(ModuleRequest(seq=seq, robot="hoap1", module="approach"))
        assert _wait(lambda: node.drain() >= 0 and len(replies) == 5)
        assert [r.seq for r in replies] == [1, 2, 3, 4, 5]

        health = node.query(keys.health("t", "behavior", "hoap1"), ServiceHealth)
        assert len(health) == 1
        assert health[0].received == 6 and health[0].dropped_invalid == 1
        assert health[0].published == 5 and health[0].pid == child.pid

        os.killpg(child.pid, signal.SIGINT)
        assert child.wait(timeout=15) == 0
        assert _wait(lambda: (token, False) in changes)
        assert (token, True) in changes
    finally:
        if child.poll() is None:
            os.killpg(child.pid, signal.SIGKILL)
        node.close()


def test_a_bad_payload_over_zenoh_is_counted(free_port: int) -> None:
    endpoint = f"tcp/127.0.0.1:{free_port}"
    a = Node(ZenohBus(zenoh_config.peer_config([endpoint], [])), "a", "r", "t")
    b = Node(ZenohBus(zenoh_config.peer_config([], [endpoint])), "b", "r", "t")
    try:
        got: list[ModuleRequest] = []
        b.subscribe(keys.module_request("t", "r"), ModuleRequest, got.append)
        b.ready()
        assert _wait(lambda: bool(a.bus.alive(keys.alive("t", "b", "r"), 0.5)))
        time.sleep(0.3)
        a.bus.put(keys.module_request("t", "r"), b"\x93\x01")
        a.bus.put(keys.module_request("t", "r"), encode(ModuleRequest(robot="r", module="kick")))
        assert _wait(lambda: b.drain() >= 0 and len(got) == 1)
        assert b.dropped_invalid == 1
    finally:
        b.close()
        a.close()
