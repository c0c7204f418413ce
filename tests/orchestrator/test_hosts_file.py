"""The hosts file: its ``secure`` folder (relative to the file) puts a host in secure mode
without ``--secure``: the host's router speaks TLS as ``router-<host>`` and each process gets
its own identity's client config."""

from __future__ import annotations

from pathlib import Path

import pytest

from orchestrator import compose, hosts, machines
from orchestrator.paths import DEFAULT_COMPOSE
from services.runtime import zenoh_config
from tests.processes import hosts_file

SPLIT = {"sim": ["sim-pass"], "hoap1": ["vision-hoap1", "selector-hoap1"]}
ROUTERS = {"sim": "tcp/127.0.0.1:7571", "hoap1": "tcp/127.0.0.1:7572"}


@pytest.fixture(autouse=True)
def _restored(monkeypatch: pytest.MonkeyPatch) -> None:
    """``on_host`` points this process's environment at the host's router: undone after."""
    for name in (
        zenoh_config.ENDPOINT_ENV,
        zenoh_config.ROUTER_CONNECT_ENV,
        zenoh_config.CONFIG_ENV,
    ):
        monkeypatch.setenv(name, "")


def test_the_hosts_files_secure_folder_makes_a_host_secure(tmp_path: Path) -> None:
    path = hosts_file(tmp_path, SPLIT, ROUTERS)
    path.write_text('secure = "certs"\n' + path.read_text())
    assert hosts.load(path).secure == tmp_path / "certs"
    project, chosen, _ = machines.on_host(compose.load(DEFAULT_COMPOSE), path, "hoap1", None, None)
    router = project.processes["router"].command
    assert "--secure" in router and "--name router-hoap1" in router
    assert "tls/127.0.0.1:7572" in router and "--connect=tls/127.0.0.1:7571" in router
    configs = {
        name: [e for e in project.processes[name].environment if e.startswith("VM_ZENOH_CONFIG=")]
        for name in ("vision-hoap1", "selector-hoap1")
    }
    assert configs["vision-hoap1"][0].endswith("client-vision-hoap1.json5")
    assert configs["selector-hoap1"][0].endswith("client-selector-hoap1.json5")
    assert sorted(chosen) == ["router", "selector-hoap1", "vision-hoap1"]


def test_without_it_a_host_is_plain(tmp_path: Path) -> None:
    path = hosts_file(tmp_path, SPLIT, ROUTERS)
    assert hosts.load(path).secure is None
    project, _, _ = machines.on_host(compose.load(DEFAULT_COMPOSE), path, "hoap1", None, None)
    assert "--secure" not in project.processes["router"].command
