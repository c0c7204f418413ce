"""`visuomotor doctor` on three loopback routers, one per host: it finds delivery between every
two hosts, and names a wrong router address, a router cut off from the others (a blocked
port) and a missing service, each with a clear line and a non-zero exit."""

from __future__ import annotations

import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path

import pytest
import zenoh

from orchestrator import doctor, hosts
from orchestrator.zenoh_graph import free_port
from services.runtime import zenoh_config

pytestmark = pytest.mark.zenoh
NAMES = ("sim", "hoap1", "hoap2")
CLI = [str(Path(sys.executable).parent / "visuomotor")]


@pytest.fixture
def routers() -> Iterator[dict[str, str]]:
    """sim and hoap1 connected; hoap2's router is up but cut off from them."""
    ends = {n: f"tcp/127.0.0.1:{free_port()}" for n in NAMES}
    sessions = [
        zenoh.open(zenoh_config.router_config(ends["sim"], [])),
        zenoh.open(zenoh_config.router_config(ends["hoap1"], [ends["sim"]])),
        zenoh.open(zenoh_config.router_config(ends["hoap2"], [])),
    ]
    try:
        yield ends
    finally:
        for session in sessions:
            session.close()


def _hosts(tmp: Path, ends: dict[str, str]) -> Path:
    processes = {"sim": ["sim-pass"], "hoap1": ["vision-hoap1"], "hoap2": ["vision-hoap2"]}
    lines = []
    for name in NAMES:
        lines += [f"[hosts.{name}]", f'router = "{ends[name]}"', f"processes = {processes[name]}"]
    path = tmp / "hosts.toml"
    path.write_text("\n".join(lines).replace("'", '"') + "\n")
    return path


def test_delivery_between_connected_hosts_and_none_to_a_cut_off_one(
    routers: dict[str, str], tmp_path: Path
) -> None:
    layout = hosts.load(_hosts(tmp_path, routers))
    sessions, checks = doctor.connect(layout, list(NAMES))
    try:
        assert all(c.ok for c in checks) and len(sessions) == 3
        found = {
            c.what: c.ok for c in doctor.delivery(sessions, doctor.all_pairs(list(NAMES)), 1.5)
        }
    finally:
        doctor.close(sessions)
    assert found["delivery sim → hoap1"] and found["delivery hoap1 → sim"]
    assert not found["delivery hoap2 → sim"] and not found["delivery hoap1 → hoap2"]


def _doctor(path: Path, *more: str) -> subprocess.CompletedProcess[str]:
    command = [*CLI, "doctor", "--hosts", str(path), *more]
    return subprocess.run(command, capture_output=True, text=True, timeout=60)


def test_the_doctor_names_each_failure_in_one_line(routers: dict[str, str], tmp_path: Path) -> None:
    cut_off = _doctor(_hosts(tmp_path, routers))
    assert cut_off.returncode != 0 and "Traceback" not in cut_off.stderr
    assert "delivery sim → hoap2: 0 probes arrived" in cut_off.stderr
    assert "vision/hoap1 on hoap1" in cut_off.stdout, "a missing service is in the table"
    wrong = dict(routers, hoap2=f"tcp/127.0.0.1:{free_port()}")
    moved = _doctor(_hosts(tmp_path, wrong))
    assert moved.returncode != 0 and f"no router answers at {wrong['hoap2']}" in moved.stderr
    gate = _doctor(_hosts(tmp_path, routers), "--gate", "hoap1")
    assert gate.returncode != 0 and "no delivery yet for host hoap1" in gate.stderr
