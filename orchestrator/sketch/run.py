"""`visuomotor run sketch` / `eval sketch`: start the graph, drive the phases, write the run.

The compose graph's mobile-robot processes are started by the launcher (in a thread of this
process, each service its own process) on a zenoh router at a free loopback port, so a run
never meets another run's bus; the model store is the run's own ``models/`` folder. With
``--in-process`` the same services run in this process on the in-memory bus: one seed then
gives one result (over zenoh, message timing differs from run to run).
"""

from __future__ import annotations

import os
import shutil
import signal
import socket
import tempfile
import threading
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path

from rich.console import Console
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

from orchestrator import compose
from orchestrator.envs.sketch import MOBILE_VISION
from orchestrator.in_process import InProcessGraph
from orchestrator.launcher import Launcher
from orchestrator.sketch.experiment import Experimenter
from orchestrator.sketch.phases import (
    EVALUATIONS,
    SHUTTLE_M_S,
    Budget,
    SketchResults,
    evaluate,
    evaluation_summary,
    run_sketch,
)
from schemas import keys
from services.learner.service import BASIS_MODEL, LearnerSettings, MobileLearnerService
from services.qlearner.service import QLearnerService, QLearnerSettings
from services.runtime import Node, ZenohBus, zenoh_config
from services.runtime.model_store import ModelStore
from services.vision.service import VisionSettings, attach
from sim.service import SimSettings

WORLD, ROBOT = "sketch", "mobile"
DEFAULT_COMPOSE = Path(__file__).resolve().parents[2] / "compose" / "process-compose.yaml"
PROCESSES = ["sim-sketch", "vision-mobile", "learner-mobile", "qlearner-mobile"]
SERVICES = [("sim", "all"), ("vision", ROBOT), ("learner", ROBOT), ("qlearner", ROBOT)]


def _interrupt(*_: object) -> None:
    raise KeyboardInterrupt


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


@contextmanager
def graph(compose_file: Path, run_dir: Path, seed: int) -> Iterator[Node]:
    """The mobile robot's processes on a private router; yields the orchestrator's node."""
    models = run_dir / "models"
    os.environ.update(
        VM_ZENOH_ENDPOINT=f"tcp/127.0.0.1:{_free_port()}",
        VM_SIM_SEED=str(seed),
        VM_LEARNER_STORE_DIR=str(models),
        VM_QLEARNER_STORE_DIR=str(models),
    )
    log = (run_dir / "services.log").open("w")
    lock = threading.Lock()

    def write(line: str) -> None:
        with lock:
            log.write(line + "\n")
            log.flush()

    launcher = Launcher(compose.load(compose_file), only=PROCESSES, out=write)
    thread = threading.Thread(target=launcher.run, daemon=True)
    signal.signal(signal.SIGTERM, _interrupt)  # unwind through the finally below: no orphans
    thread.start()
    node = Node(ZenohBus(zenoh_config.client_config()), "orchestrator", ROBOT, WORLD)
    try:
        end = time.monotonic() + 120.0
        for service, robot in SERVICES:
            while not node.bus.alive(keys.alive(WORLD, service, robot), timeout_s=1.0):
                if time.monotonic() > end or not thread.is_alive():
                    raise RuntimeError(f"{service} did not come up (see {run_dir}/services.log)")
        yield node
    finally:
        node.close()
        launcher.stop()
        thread.join(timeout=30.0)
        launcher.shutdown()  # whatever a stuck thread left: every process group is stopped
        log.close()


class SketchGraph(InProcessGraph):
    """The mobile robot's services on the in-memory bus, with compose's vision tuning
    (the gym env's ``MOBILE_VISION``)."""

    def __init__(self, run_dir: Path, seed: int) -> None:
        super().__init__(SimSettings(world=WORLD, layout="sketch", seed=seed))
        description = self.core.description(ROBOT)
        store = run_dir / "models"
        vision = VisionSettings(
            world=WORLD, robot=ROBOT, store_dir=store, **MOBILE_VISION.model_dump()
        )
        attach(self.node("vision", ROBOT), vision, description)
        learner = LearnerSettings(world=WORLD, robot=ROBOT, store_dir=store)
        MobileLearnerService(self.node("learner", ROBOT), learner, description)
        qlearner = QLearnerSettings(world=WORLD, robot=ROBOT, store_dir=store)
        QLearnerService(self.node("qlearner", ROBOT), qlearner, description)
        self.orchestrator = self.node("orchestrator", ROBOT)


@contextmanager
def experimenter(
    compose_file: Path, run_dir: Path, seed: int, in_process: bool
) -> Iterator[Experimenter]:
    """The experimenter on the compose graph's processes, or on the in-process graph."""
    if not in_process:
        with graph(compose_file, run_dir, seed) as node:
            yield Experimenter(node, WORLD, ROBOT, log=run_dir / "episodes.jsonl")
        return
    with local_experimenter(run_dir, seed) as (ex, _):
        yield ex


@contextmanager
def local_experimenter(run_dir: Path, seed: int) -> Iterator[tuple[Experimenter, SketchGraph]]:
    """The experimenter on the in-process graph, and the graph (its sim core for analyses)."""
    local = SketchGraph(run_dir, seed)
    try:
        log = run_dir / "episodes.jsonl"
        yield Experimenter(local.orchestrator, WORLD, ROBOT, log=log, pump=local.pump), local
    finally:
        local.close()


def quiet(name: str, total: int) -> Callable[[int], None]:
    """Progress that shows nothing (evaluations run from scripts)."""
    return lambda n: None


@contextmanager
def copied_models(run_dir: Path) -> Iterator[Path]:
    """A scratch run folder holding a copy of a finished run's models (the run is not written
    to); FileNotFoundError when the run has no stage-1 basis."""
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        shutil.copytree(run_dir / "models", work / "models")
        if ModelStore(work / "models").latest(ROBOT, BASIS_MODEL) is None:
            raise FileNotFoundError(f"{run_dir} has no {BASIS_MODEL} model")
        yield work


def execute(
    compose_file: Path,
    run_dir: Path,
    seed: int,
    budget: Budget,
    console: Console,
    in_process: bool = False,
) -> SketchResults:
    """The whole experiment with progress bars."""
    run_dir.mkdir(parents=True, exist_ok=True)
    columns = (
        TextColumn("{task.description:<34}"),
        BarColumn(),
        MofNCompleteColumn(),
        TimeElapsedColumn(),
    )
    with (
        Progress(*columns, console=console) as bars,
        experimenter(compose_file, run_dir, seed, in_process) as ex,
    ):

        def progress(name: str, total: int) -> Callable[[int], None]:
            if total <= 0:  # a phase the budget leaves out gets no bar
                return lambda n: None
            task = bars.add_task(name, total=total)
            return lambda n: bars.advance(task, n)

        return run_sketch(ex, ModelStore(run_dir / "models"), seed, budget, progress)


def evaluate_stored(
    run_dir: Path,
    seed: int,
    episodes: int,
    only: tuple[str, ...] = EVALUATIONS,
    shuttle_m_s: float = SHUTTLE_M_S,
) -> dict[str, object]:
    """``evaluation_summary`` of the evaluation's parts ``only``, in process, on the models a
    finished run stored, from the same unseen starts as ``visuomotor eval sketch --seed S``.
    Nothing is learned and the run is not written to (its models are copied). Why: stage 2
    and 3 learning differs from run to run more than many a change to stage 4 moves the
    results, so one change is best measured on one set of tables."""
    wall_s: dict[str, float] = {}
    with copied_models(run_dir) as work, local_experimenter(work, seed) as (ex, _):
        budget = Budget(eval_episodes=episodes, shuttle_m_s=shuttle_m_s)
        evaluation = evaluate(ex, seed, budget, quiet, only, wall_s)
    return {
        **evaluation_summary(evaluation),
        "shuttle_m_s": shuttle_m_s,
        "wall_s": {k: round(v, 1) for k, v in wall_s.items()},
    }
