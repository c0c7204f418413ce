"""An experiment drives a graph that `visuomotor up` started, with one service swapped for an
instance started by hand: the experimenter attaches through the router, like any client."""

from __future__ import annotations

import os
import subprocess
import sys
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import pytest

from orchestrator.sketch.experiment import Experimenter, Start
from orchestrator.sketch.processes import PROCESSES, ROBOT, WORLD
from orchestrator.zenoh_graph import attached, free_port
from schemas import keys
from schemas.health import ServiceHealth
from services.models.motion_basis import MotionBasis
from services.models.names import BASIS_MODEL
from services.runtime.model_store import ModelStore
from tests.processes import stop_group

VISUOMOTOR = str(Path(sys.executable).with_name("visuomotor"))


@contextmanager
def _process(
    command: list[str], env: dict[str, str], log: Path
) -> Iterator[subprocess.Popen[bytes]]:
    """A process group started with ``env`` (its output in ``log``), stopped at the end."""
    with log.open("w") as out:
        proc = subprocess.Popen(
            command, env=env, stdout=out, stderr=subprocess.STDOUT, start_new_session=True
        )
        try:
            yield proc
        finally:
            stop_group(proc)


@pytest.mark.slow
@pytest.mark.timeout(600)
def test_an_experiment_attaches_to_an_up_graph_with_a_hand_started_vision(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Stage 1 runs on `up`'s sim, learner and qlearner and a vision started by hand."""
    store = tmp_path / "models"
    endpoint = f"tcp/127.0.0.1:{free_port()}"
    env = dict(os.environ, VM_ZENOH_ENDPOINT=endpoint, VM_SKETCH_STORE_DIR=str(store))
    monkeypatch.setenv("VM_ZENOH_ENDPOINT", endpoint)
    graph = [VISUOMOTOR, "up", "--except", "vision-mobile"]
    graph += [f"--only={PROCESSES[s]}" for s in ("sim", "learner", "qlearner")]
    vision = [sys.executable, "-m", "services.vision", "--world", WORLD, "--robot", ROBOT]
    vision += ["--search-px", "48", "--min-contrast-per-px", "0.5", "--store-dir", str(store)]
    with (
        _process(graph, env, tmp_path / "up.log"),
        _process(vision, env, tmp_path / "vision.log") as by_hand,
        attached(WORLD, ROBOT, list(PROCESSES)) as node,
    ):
        ex = Experimenter(node, WORLD, ROBOT)
        report = ex.wander(Start((-1.0, 0.0), 0.0), 30, 1, lambda _: None)
        serving = node.query(keys.health(WORLD, "vision", ROBOT), ServiceHealth)
    assert report.finished and report.metrics["K"] >= 1
    assert [h.pid for h in serving] == [by_hand.pid]
    assert ModelStore(store).latest(ROBOT, BASIS_MODEL, MotionBasis.from_bytes) is not None
