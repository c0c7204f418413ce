"""Zenoh configurations: loopback with no setup by default, a file for anything else.

By default one router process (``visuomotor router``) listens on loopback and every service is
its client, with multicast scouting off, so nothing leaves the machine and nothing needs
setting up. ``--zenoh-config FILE`` or ``VM_ZENOH_CONFIG`` selects a zenoh JSON5 file instead
(``compose/zenoh/`` has ones for splitting the graph across machines, with TLS). A service
takes only a client's file; the router takes only a router's (``visuomotor router --config
FILE`` or ``VM_ZENOH_ROUTER_CONFIG``), so neither silently opens the other kind.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import zenoh

DEFAULT_ENDPOINT = "tcp/127.0.0.1:7447"
ENDPOINT_ENV = "VM_ZENOH_ENDPOINT"
CONFIG_ENV = "VM_ZENOH_CONFIG"
ROUTER_CONFIG_ENV = "VM_ZENOH_ROUTER_CONFIG"
ROUTER_CONNECT_ENV = "VM_ZENOH_ROUTER_CONNECT"
"""Comma-separated routers of the other hosts the loopback router connects to."""


class ConfigError(ValueError):
    """A zenoh config file that is missing or of the wrong kind (a one-line message)."""


def endpoint() -> str:
    """The loopback router endpoint (``VM_ZENOH_ENDPOINT`` moves it, e.g. for tests)."""
    return os.environ.get(ENDPOINT_ENV, DEFAULT_ENDPOINT)


def _no_scouting() -> dict[str, object]:
    return {"multicast": {"enabled": False}, "gossip": {"enabled": False}}


def client_json(connect_timeout_ms: int = -1, router: str | None = None) -> dict[str, object]:
    """A client of the loopback router (or of ``router``), as the JSON a config file holds."""
    return {
        "mode": "client",
        "connect": {"endpoints": [router or endpoint()], "timeout_ms": connect_timeout_ms},
        "scouting": _no_scouting(),
    }


def client_config(connect_timeout_ms: int = -1, router: str | None = None) -> zenoh.Config:
    """A client of the loopback router (or of ``router``); by default it waits for the router
    to appear."""
    return zenoh.Config.from_json5(json.dumps(client_json(connect_timeout_ms, router)))


def router_config(listen: str | None = None, connect: list[str] | None = None) -> zenoh.Config:
    """A plain router on ``listen`` connected to ``connect``; by default the one at the head of
    the compose graph: on ``endpoint()``, connected to the other hosts' routers of
    ``VM_ZENOH_ROUTER_CONNECT`` (none by default)."""
    if connect is None:
        connect = [e for e in os.environ.get(ROUTER_CONNECT_ENV, "").split(",") if e]
    conf = {
        "mode": "router",
        "listen": {"endpoints": [listen or endpoint()]},
        "connect": {"endpoints": connect},
        "scouting": _no_scouting(),
    }
    return zenoh.Config.from_json5(json.dumps(conf))


def peer_json(listen: list[str], connect: list[str]) -> dict[str, object]:
    """The JSON config of a peer with explicit endpoints and no scouting."""
    return {
        "mode": "peer",
        "listen": {"endpoints": listen},
        "connect": {"endpoints": connect},
        "scouting": _no_scouting(),
    }


def peer_config(listen: list[str], connect: list[str]) -> zenoh.Config:
    """A peer with explicit endpoints and no scouting (tests: two sessions, no router)."""
    return zenoh.Config.from_json5(json.dumps(peer_json(listen, connect)))


def _tls(certs: Path, name: str, side: str) -> dict[str, object]:
    """The TLS block of identity ``name`` with its files in ``certs`` (``side``: listen or
    connect): mutual authentication against the project's CA."""
    return {
        "root_ca_certificate": str(certs / "ca.pem"),
        f"{side}_private_key": str(certs / f"{name}-key.pem"),
        f"{side}_certificate": str(certs / f"{name}.pem"),
        "enable_mtls": True,
    }


def secure_router_config(
    certs: Path,
    name: str,
    listen: list[str],
    connect: list[str],
    access_control: dict[str, object],
) -> zenoh.Config:
    """A router of secure mode: TLS with client certificates on every link, to its clients and
    the other hosts' routers, and zenoh's access control keyed on their common names."""
    tls = _tls(certs, name, "listen") | _tls(certs, name, "connect")
    conf = {
        "mode": "router",
        "listen": {"endpoints": listen},
        "connect": {"endpoints": connect},
        "scouting": _no_scouting(),
        "transport": {"link": {"tls": tls}},
        "access_control": access_control,
    }
    return zenoh.Config.from_json5(json.dumps(conf))


def secure_client_json(
    certs: Path, name: str, endpoint: str, connect_timeout_ms: int = -1
) -> dict[str, object]:
    """A client of a secure router as identity ``name``, as the JSON a config file holds."""
    tls = {"transport": {"link": {"tls": _tls(certs, name, "connect")}}}
    return client_json(connect_timeout_ms, endpoint) | tls


def secure_client_config(
    certs: Path, name: str, endpoint: str, connect_timeout_ms: int = -1
) -> zenoh.Config:
    """A client of a secure router, as identity ``name``."""
    conf = secure_client_json(certs, name, endpoint, connect_timeout_ms)
    return zenoh.Config.from_json5(json.dumps(conf))


def mode(config: zenoh.Config) -> str:
    """A config's zenoh mode: ``router``, ``peer`` or ``client``."""
    return str(json.loads(config.get_json("mode")))


def _from_file(file: Path, wanted: set[str], hint: str) -> zenoh.Config:
    if not file.is_file():
        raise FileNotFoundError(f"zenoh config {file} does not exist")
    config = zenoh.Config.from_file(str(file))
    if mode(config) not in wanted:
        raise ConfigError(f"zenoh config {file} is a {mode(config)}'s: {hint}")
    return config


def load(path: str | Path | None = None, connect_timeout_ms: int = -1) -> zenoh.Config:
    """The config a service opens: ``path``, else ``$VM_ZENOH_CONFIG``, else the loopback client
    (which waits ``connect_timeout_ms`` for the router; -1: as long as it takes)."""
    chosen = path or os.environ.get(CONFIG_ENV)
    if not chosen:
        return client_config(connect_timeout_ms)
    hint = "a service takes a client's config (such as compose/zenoh/client-lan.json5)"
    return _from_file(Path(chosen), {"client", "peer"}, hint)


def load_router(path: str | Path | None = None) -> zenoh.Config:
    """The config the router opens: ``path``, else ``$VM_ZENOH_ROUTER_CONFIG``, else the
    loopback router."""
    chosen = path or os.environ.get(ROUTER_CONFIG_ENV)
    if not chosen:
        return router_config()
    hint = "the router takes a router's config (such as compose/zenoh/router-lan.json5)"
    return _from_file(Path(chosen), {"router"}, hint)


def listen_endpoints(config: zenoh.Config) -> list[str]:
    """Where a config listens."""
    return list(json.loads(config.get_json("listen/endpoints")))
