"""A client built from the exported WIRE.md and JSON Schemas alone drives a real sim."""

from __future__ import annotations

import ast
import os
import signal
import socket
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path

import pytest

from orchestrator.wire import export
from tests.processes import stop_group
from tests.schemas import wire_client
from tests.schemas.wire_client import Brain, Wire, array

pytestmark = pytest.mark.zenoh
ROOT = Path(__file__).resolve().parents[2]
WORLD, ROBOT = "wirecheck", "mobile"


def test_the_client_imports_no_project_module() -> None:
    tree = ast.parse(Path(wire_client.__file__).read_text())
    imported: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            imported |= {alias.name.split(".")[0] for alias in node.names}
        elif isinstance(node, ast.ImportFrom) and node.module:
            imported.add(node.module.split(".")[0])
    assert imported <= wire_client.ALLOWED_IMPORTS


def _start(args: list[str], endpoint: str, log: Path) -> subprocess.Popen[bytes]:
    env = {**os.environ, "VM_ZENOH_ENDPOINT": endpoint, "PYTHONUNBUFFERED": "1"}
    with log.open("wb") as out:
        return subprocess.Popen(
            [sys.executable, *args],
            cwd=ROOT,
            env=env,
            stdout=out,
            stderr=subprocess.STDOUT,
            start_new_session=True,
        )


def _stop(process: subprocess.Popen[bytes]) -> None:
    stop_group(process, signal.SIGINT, 15.0)


def _listening(port: int, deadline_s: float) -> bool:
    end = time.monotonic() + deadline_s
    while time.monotonic() < end:
        with socket.socket() as sock:
            if sock.connect_ex(("127.0.0.1", port)) == 0:
                return True
        time.sleep(0.1)
    return False


@pytest.fixture
def sim_endpoint(free_port: int, tmp_path: Path) -> Iterator[str]:
    """A router on a free port and a sim of the sketch layout on it."""
    endpoint = f"tcp/127.0.0.1:{free_port}"
    router = _start(["-m", "services.runtime.router"], endpoint, tmp_path / "router.log")
    sim = None
    try:
        assert _listening(free_port, 20.0), (tmp_path / "router.log").read_text()
        sim_args = ["-m", "sim", "--world", WORLD, "--layout", "sketch", "--log-level", "WARNING"]
        sim = _start(sim_args, endpoint, tmp_path / "sim.log")
        yield endpoint
        assert sim.poll() is None, (tmp_path / "sim.log").read_text()
    finally:
        if sim is not None:
            _stop(sim)
        _stop(router)


def test_a_foreign_client_runs_primitives(tmp_path: Path, sim_endpoint: str) -> None:
    folder = tmp_path / "schemas"
    export(folder)
    wire = Wire(folder)
    brain = Brain(wire, sim_endpoint, WORLD, ROBOT, service="qlearner")
    try:
        described = brain.description(deadline_s=45.0)
        assert described["robot"] == ROBOT
        camera = described["camera"]
        spec = described["primitives"][0]
        params = {p["name"]: (p["min"] + p["max"]) / 2 for p in spec["params"]}

        brain.command(1, spec["name"], params)
        statuses, frames = brain.until_ended(1, deadline_s=30.0)
        assert [s["state"] for s in statuses] == ["running", "done"]
        assert all(s["primitive"] == spec["name"] for s in statuses)
        assert frames, "no frame while the command ran"
        assert [f["last_of_command"] for f in frames][-1] is True
        assert statuses[-1]["last_frame_index"] == frames[-1]["frame_index"]
        image = array(frames[-1]["image"])
        assert image.shape == (camera["height_px"], camera["width_px"], 3)
        assert image.dtype.str == "|u1" and image.any()

        # A refused command leaves the robot waiting; the next one runs.
        done = statuses[-1]["stamp_s"]
        brain.command(2, "no_such_primitive", {}, stamp_s=done)
        refused, none = brain.until_ended(2, deadline_s=10.0)
        assert [s["state"] for s in refused] == ["refused"] and not none
        brain.command(3, spec["name"], params, stamp_s=done)
        statuses, frames = brain.until_ended(3, deadline_s=30.0)
        assert [s["state"] for s in statuses] == ["running", "done"]
        assert statuses[-1]["stamp_s"] > done and frames[-1]["last_of_command"]
    finally:
        brain.close()
