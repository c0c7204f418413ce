"""The default loopback router + clients path works, and every shipped zenoh config loads."""

from __future__ import annotations

import time
from pathlib import Path

import pytest
import zenoh

from schemas import keys
from schemas.learning import ModuleRequest
from services.runtime import Node, ZenohBus, zenoh_config
from services.runtime import router as router_mod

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
    assert not router_mod.reachable(300)
    router = zenoh.open(zenoh_config.router_config())
    try:
        a = Node(ZenohBus(zenoh_config.load()), "a", "r", "w")
        b = Node(ZenohBus(zenoh_config.load()), "b", "r", "w")
        got: list[ModuleRequest] = []
        b.subscribe(keys.module_request("w", "r"), ModuleRequest, got.append)
        a.ready()
        b.ready()
        time.sleep(0.5)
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


def test_a_service_refuses_a_routers_file_and_the_router_a_clients() -> None:
    compose = ROOT / "compose" / "zenoh"
    with pytest.raises(zenoh_config.ConfigError, match="a router's: a service takes a client"):
        zenoh_config.load(compose / "router-lan.json5")
    with pytest.raises(zenoh_config.ConfigError, match="a client's: the router takes a router"):
        zenoh_config.load_router(compose / "client-lan.json5")
    router = zenoh_config.load_router(compose / "router-lan.json5")
    assert zenoh_config.listen_endpoints(router) == ["tcp/0.0.0.0:7447"]
    assert zenoh_config.mode(zenoh_config.load(compose / "client-lan.json5")) == "client"
