"""The default loopback router + clients path works, and every shipped zenoh config loads."""

from __future__ import annotations

import ctypes
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import zenoh

from orchestrator.probe import router_delivers
from schemas import keys
from schemas.learning import ModuleRequest
from services.runtime import Node, ZenohBus, zenoh_config

ROOT = Path(__file__).resolve().parents[2]


@pytest.mark.parametrize(
    "path", sorted((ROOT / "compose" / "zenoh").glob("*.json5")), ids=lambda p: p.name
)
def test_shipped_configs_parse(path: Path) -> None:
    zenoh.Config.from_file(str(path))


def test_missing_config_file_is_a_clear_error(tmp_path: Path) -> None:
    with pytest.raises(FileNotFoundError, match="does not exist"):
        zenoh_config.load(tmp_path / "nope.json5")


@pytest.mark.zenoh
def test_clients_talk_through_the_loopback_router(free_port: int, monkeypatch) -> None:
    monkeypatch.setenv(zenoh_config.ENDPOINT_ENV, f"tcp/127.0.0.1:{free_port}")
    monkeypatch.delenv(zenoh_config.CONFIG_ENV, raising=False)
    assert "no router answers" in (router_delivers(300) or "")
    router = zenoh.open(zenoh_config.router_config())
    try:
        assert router_delivers() is None
        a = Node(ZenohBus(zenoh_config.load()), "a", "r", "w")
        b = Node(ZenohBus(zenoh_config.load()), "b", "r", "w")
        got: list[ModuleRequest] = []
        b.subscribe(keys.module_request("w", "r"), ModuleRequest, got.append)
        nobody = keys.module_request("w", "nobody")
        for key in (keys.module_request("w", "r"), nobody):
            a.bus.wanted(key)  # declares the publisher; zenoh learns its subscribers
        a.ready()
        b.ready()
        time.sleep(0.5)
        assert a.bus.wanted(keys.module_request("w", "r")), "b reads it, through the router"
        assert not a.bus.wanted(nobody)
        a.publisher(keys.module_request("w", "r"), ModuleRequest).put(
            ModuleRequest(robot="r", module="approach")
        )
        end = time.monotonic() + 5
        while not got and time.monotonic() < end:
            b.spin_once(0.1)
        assert [m.module for m in got] == ["approach"]
        assert sorted(a.bus.alive(keys.alive("w", "*", "*"), 1.0)) == [
            keys.alive("w", "a", "r"),
            keys.alive("w", "b", "r"),
        ]
        a.close()
        b.close()
    finally:
        router.close()


@pytest.mark.zenoh
def test_the_routers_probe_fails_on_a_router_that_delivers_nothing(
    free_port: int, monkeypatch
) -> None:
    """A router that accepts clients but passes no message (all denied) is not ready."""
    monkeypatch.setenv(zenoh_config.ENDPOINT_ENV, f"tcp/127.0.0.1:{free_port}")
    monkeypatch.delenv(zenoh_config.CONFIG_ENV, raising=False)
    config = zenoh_config.router_config()
    nothing = {"enabled": True, "default_permission": "deny", "rules": [], "subjects": []}
    config.insert_json5("access_control", json.dumps(nothing | {"policies": []}))
    with zenoh.open(config):
        assert router_delivers(timeout_s=1.0) == "delivery put → get: 0 probes arrived in 1 s"


def test_a_service_refuses_a_routers_file_and_the_router_a_clients() -> None:
    compose = ROOT / "compose" / "zenoh"
    with pytest.raises(zenoh_config.ConfigError, match="a router's: a service takes a client"):
        zenoh_config.load(compose / "router-lan.json5")
    with pytest.raises(zenoh_config.ConfigError, match="a client's: the router takes a router"):
        zenoh_config.load_router(compose / "client-lan.json5")
    router = zenoh_config.load_router(compose / "router-lan.json5")
    assert zenoh_config.listen_endpoints(router) == ["tcp/0.0.0.0:7447"]
    assert zenoh_config.mode(zenoh_config.load(compose / "client-lan.json5")) == "client"


@pytest.mark.zenoh
@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="tgkill is Linux's")
def test_the_router_stops_on_sigterm_whichever_thread_it_lands_in(free_port: int) -> None:
    """A signal the kernel hands to one of zenoh's threads still stops the router."""
    env = os.environ | {zenoh_config.ENDPOINT_ENV: f"tcp/127.0.0.1:{free_port}"}
    command = [str(Path(sys.executable).parent / "visuomotor"), "router"]
    proc = subprocess.Popen(command, env=env, stdout=subprocess.PIPE, text=True)
    try:
        assert proc.stdout is not None and "listening on" in proc.stdout.readline()
        others = sorted(int(t) for t in os.listdir(f"/proc/{proc.pid}/task") if int(t) != proc.pid)
        assert others, "the router runs zenoh's threads beside its main one"
        tgkill = 234 if os.uname().machine == "x86_64" else 131  # the syscall's number
        assert (
            ctypes.CDLL(None, use_errno=True).syscall(tgkill, proc.pid, others[-1], signal.SIGTERM)
            == 0
        )
        assert proc.wait(timeout=10) == 0
    finally:
        proc.kill()
        proc.wait()
