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
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import pytest
import zenoh

from orchestrator.wire import export
from tests.processes import stop_group
from tests.schemas import wire_client
from tests.schemas.wire_client import Answers, Brain, Wire, array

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


@contextmanager
def _sim(endpoint: str, log: Path, *args: str) -> Iterator[None]:
    """A sim with these arguments on the router at ``endpoint``, which it must outlive."""
    sim = _start(["-m", "sim", *args, "--log-level", "WARNING"], endpoint, log)
    try:
        yield
        assert sim.poll() is None, log.read_text()
    finally:
        _stop(sim)


@pytest.fixture
def router_endpoint(free_port: int, tmp_path: Path) -> Iterator[str]:
    """A router on a free port."""
    endpoint = f"tcp/127.0.0.1:{free_port}"
    router = _start(["-m", "services.runtime.router"], endpoint, tmp_path / "router.log")
    try:
        assert _listening(free_port, 20.0), (tmp_path / "router.log").read_text()
        yield endpoint
    finally:
        _stop(router)


@pytest.fixture
def wire(tmp_path: Path) -> Wire:
    """The rules read from a fresh export."""
    folder = tmp_path / "schemas"
    export(folder)
    return Wire(folder)


SKETCH = ("--world", WORLD, "--layout", "sketch")


def _run(
    brain: Brain, seq: int, primitive: str, params: dict[str, float], stamp_s: float
) -> Answers:
    brain.command(seq, primitive, params, stamp_s=stamp_s)
    return brain.until_ended(seq, deadline_s=30.0)


def test_a_foreign_client_runs_primitives(tmp_path: Path, router_endpoint: str, wire: Wire) -> None:
    with _sim(router_endpoint, tmp_path / "sim.log", *SKETCH):
        brain = Brain(wire, router_endpoint, WORLD, ROBOT, service="qlearner")
        try:
            _runs_primitives(brain, wire)
        finally:
            brain.close()


def _runs_primitives(brain: Brain, wire: Wire) -> None:
    described = brain.description(deadline_s=45.0)
    assert described["robot"] == ROBOT
    camera = described["camera"]
    spec = described["primitives"][0]
    params = {p["name"]: (p["min"] + p["max"]) / 2 for p in spec["params"]}

    got = _run(brain, 1, spec["name"], params, 0.0)
    assert got.states == ["running", "done"]
    assert all(s["primitive"] == spec["name"] for s in got.statuses)
    assert got.frames, "no frame while the command ran"
    assert [f["last_of_command"] for f in got.frames][-1] is True
    assert got.statuses[-1]["last_frame_index"] == got.frames[-1]["frame_index"]
    image = array(got.frames[-1]["image"])
    assert image.shape == (camera["height_px"], camera["width_px"], 3)
    assert image.dtype.str == "|u1" and image.any()

    # Proprioception every period WIRE.md gives, and once more at the end.
    start, end = got.statuses[0]["stamp_s"], got.statuses[-1]["stamp_s"]
    period = wire.proprio_period_s(described["spec_name"])
    stamps = [p["stamp_s"] - start for p in got.proprio]
    expected = [period * k for k in range(1, len(stamps))] + [end - start]
    assert len(stamps) >= 2 and stamps == pytest.approx(expected, abs=1e-6)

    # A refused command leaves the robot waiting; the next one runs.
    done = got.statuses[-1]["stamp_s"]
    refused = _run(brain, 2, "no_such_primitive", {}, done)
    assert refused.states == ["refused"] and not refused.frames
    got = _run(brain, 3, spec["name"], params, done)
    assert got.states == ["running", "done"]
    assert got.statuses[-1]["stamp_s"] > done and got.frames[-1]["last_of_command"]

    # seq may skip.
    done = got.statuses[-1]["stamp_s"]
    assert _run(brain, 10, spec["name"], params, done).states == ["running", "done"]


def test_a_gone_brains_robot_gets_a_safe_stop(
    tmp_path: Path, router_endpoint: str, wire: Wire
) -> None:
    """The hold carries the last command that ran, and ends with its second last frame."""
    args = (*SKETCH, "--silent-timeout-s", "1")
    with _sim(router_endpoint, tmp_path / "sim.log", *args):
        brain = Brain(wire, router_endpoint, WORLD, ROBOT, service="mybrain")
        try:
            spec = brain.description(deadline_s=45.0)["primitives"][0]
            ran = _run(brain, 1, spec["name"], {}, 0.0)
            assert ran.states == ["running", "done"]
            assert _run(brain, 2, "no_such_primitive", {}, 0.0).states == ["refused"]
            watcher = Brain(wire, router_endpoint, WORLD, ROBOT, service=None)
        finally:
            brain.close()
        try:
            gone = time.monotonic()
            held = watcher.until_ended(1, deadline_s=30.0)
            assert time.monotonic() - gone >= 0.9, "held before the silent timeout"
        finally:
            watcher.close()
    assert held.states == ["timeout"] and held.statuses[0]["primitive"] == "stop"
    assert [f["last_of_command"] for f in held.frames] == [False] * (len(held.frames) - 1) + [True]
    assert len(held.frames) >= 2 and held.frames[-1]["frame_index"] > ran.frames[-1]["frame_index"]
    assert held.statuses[0]["last_frame_index"] == held.frames[-1]["frame_index"]
    assert held.proprio, "no proprioception during the hold"


def test_one_humanoid_runs_alone_on_the_sim_wire_md_names(
    tmp_path: Path, router_endpoint: str, wire: Wire
) -> None:
    """WIRE.md's command for one humanoid gives a sim that runs it; on the default layout the
    other humanoid, which has no brain, stalls it."""
    alone = wire.one_robot_sim("hoap1", "alone")
    with (
        _sim(router_endpoint, tmp_path / "alone.log", *alone),
        _sim(router_endpoint, tmp_path / "pair.log", "--world", "pair"),
    ):
        for world, ends in (("alone", True), ("pair", False)):
            brain = Brain(wire, router_endpoint, world, "hoap1", service="mybrain")
            try:
                spec = brain.description(deadline_s=45.0)["primitives"][0]
                params = {p["name"]: (p["min"] + p["max"]) / 2 for p in spec["params"]}
                brain.command(1, spec["name"], params)
                if ends:
                    got = brain.until_ended(1, deadline_s=30.0)
                    assert got.states == ["running", "done"]
                    _refuses_a_nan(brain, spec, params, got.statuses[-1]["stamp_s"])
                else:
                    with pytest.raises(TimeoutError, match=r"\[\{.*'running'"):
                        brain.until_ended(1, deadline_s=3.0)
            finally:
                brain.close()


def _refuses_a_nan(
    brain: Brain, spec: dict[str, Any], params: dict[str, float], stamp_s: float
) -> None:
    """A NaN parameter fits the JSON Schema but not the model: the sim answers it, refused,
    and the robot still waits for a command."""
    first = spec["params"][0]["name"]
    refused = _run(brain, 2, spec["name"], {**params, first: float("nan")}, stamp_s)
    assert refused.states == ["refused"] and refused.statuses[0]["primitive"] == spec["name"]
    assert refused.statuses[0]["reason"].startswith(f"invalid: PrimitiveCommand.params.{first}")
    assert _run(brain, 3, spec["name"], params, stamp_s).states == ["running", "done"]


def test_the_sample_config_waits_for_a_router_and_a_timeout_gives_up(
    free_port: int, wire: Wire
) -> None:
    """``timeout_ms: -1`` blocks while no router listens; a positive one raises after it."""
    nobody = f"tcp/127.0.0.1:{free_port}"
    began = time.monotonic()
    with pytest.raises(zenoh.ZError, match="Unable to connect"):
        zenoh.open(wire.config(nobody, timeout_ms=300))
    assert time.monotonic() - began < 5.0
    code = (
        "import sys; from pathlib import Path; import zenoh; "
        "from tests.schemas.wire_client import Wire; "
        "zenoh.open(Wire(Path(sys.argv[1])).config(sys.argv[2]))"
    )
    opening = subprocess.Popen(
        [sys.executable, "-c", code, str(wire.folder), nobody], cwd=ROOT, start_new_session=True
    )
    try:
        with pytest.raises(subprocess.TimeoutExpired):
            opening.wait(timeout=3.0)
    finally:
        stop_group(opening, signal.SIGKILL, 5.0)
