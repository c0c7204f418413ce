"""`visuomotor run sketch` / `eval sketch`: start the graph, drive the phases, write the run.

The compose graph's mobile-robot processes run on a private router
(:mod:`orchestrator.zenoh_graph`); the model store is the run's own ``models/`` folder. With
``--in-process`` the same services run in this process on the in-memory bus; a seed gives the
same models and figures either way (``benchmarks/determinism.py``).
"""

from __future__ import annotations

import shutil
import tempfile
import threading
import time
from collections.abc import Callable, Iterator
from contextlib import ExitStack, contextmanager
from dataclasses import dataclass
from pathlib import Path

from rich.console import Console
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

from orchestrator import compose
from orchestrator.in_process import InProcessGraph
from orchestrator.paths import DEFAULT_COMPOSE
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
from orchestrator.sketch.processes import PROCESSES, ROBOT, WORLD, settings, variables
from orchestrator.zenoh_graph import attached, zenoh_graph
from services.learner.service import LearnerSettings
from services.learner.service import attach as attach_learner
from services.models.motion_basis import MotionBasis
from services.models.names import BASIS_MODEL
from services.qlearner.movers import MoverGuard
from services.qlearner.service import QLearnerService, QLearnerSettings
from services.runtime import Node, ServiceSettings
from services.runtime.model_store import ModelStore
from services.vision.service import VisionSettings, attach
from sim.service import SimSettings


@contextmanager
def graph(compose_file: Path, run_dir: Path, seed: int) -> Iterator[Node]:
    """The mobile robot's processes on a private router; yields the orchestrator's node."""
    env = variables(run_dir, seed)
    with zenoh_graph(compose_file, run_dir, WORLD, ROBOT, PROCESSES, env) as node:
        yield node


class SketchGraph(InProcessGraph):
    """The mobile robot's services on the in-memory bus, each with the settings its compose
    process gives it for this run folder and seed; ``guard_type`` is the qlearner's mover guard
    (a benchmark's oracle in its place)."""

    def __init__(
        self,
        run_dir: Path,
        seed: int,
        compose_file: Path = DEFAULT_COMPOSE,
        guard_type: type[MoverGuard] = MoverGuard,
    ) -> None:
        env = variables(run_dir, seed)
        sim = settings("sim", SimSettings, compose_file, env)
        super().__init__(sim)
        description = self.core.description(ROBOT)
        vision = settings("vision", VisionSettings, compose_file, env)
        self.brain("vision", ROBOT, lambda node: attach(node, vision, description))
        learner = settings("learner", LearnerSettings, compose_file, env)
        self.brain("learner", ROBOT, lambda node: attach_learner(node, learner, description))
        qlearner = settings("qlearner", QLearnerSettings, compose_file, env)
        self.brain(
            "qlearner",
            ROBOT,
            lambda node: QLearnerService(node, qlearner, description, guard_type),
        )
        self.store_dir = learner.store_dir
        self.settings: dict[str, ServiceSettings] = {
            "sim": sim,
            "vision": vision,
            "learner": learner,
            "qlearner": qlearner,
        }
        """What each service runs with."""
        self.orchestrator = self.node("orchestrator", ROBOT)


@dataclass(frozen=True)
class Attach:
    """A sketch graph that already runs (``visuomotor up``, process-compose, other hosts): the
    zenoh config that reaches its router and the model store its services write to."""

    zenoh_config: Path | None = None
    store_dir: Path = Path("models")


@contextmanager
def experimenter(
    compose_file: Path, run_dir: Path, seed: int, in_process: bool, attach: Attach | None = None
) -> Iterator[Experimenter]:
    """The experimenter on the compose graph's processes, on a running graph, or on the
    in-process graph."""
    if attach is not None:
        run_dir.mkdir(parents=True, exist_ok=True)
        with attached(WORLD, ROBOT, list(PROCESSES), attach.zenoh_config) as node:
            yield Experimenter(node, WORLD, ROBOT, log=run_dir / "episodes.jsonl")
        return
    if not in_process:
        with graph(compose_file, run_dir, seed) as node:
            yield Experimenter(node, WORLD, ROBOT, log=run_dir / "episodes.jsonl")
        return
    with local_experimenter(run_dir, seed, compose_file) as (ex, _):
        yield ex


@contextmanager
def local_experimenter(
    run_dir: Path,
    seed: int,
    compose_file: Path = DEFAULT_COMPOSE,
    guard_type: type[MoverGuard] = MoverGuard,
) -> Iterator[tuple[Experimenter, SketchGraph]]:
    """The experimenter on the in-process graph, and the graph (its sim core for analyses)."""
    local = SketchGraph(run_dir, seed, compose_file, guard_type)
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
        stored = ModelStore(work / "models").latest(ROBOT, BASIS_MODEL, MotionBasis.from_bytes)
        if stored is None:
            raise FileNotFoundError(f"{run_dir} has no {BASIS_MODEL} model")
        yield work


#: What each phase does, printed as it starts (``{n}``: its actions or episodes).
PHASE_LINES = {
    "stage 1: wander": "stage 1: wandering {n} random actions to learn the floor-flow basis "
    "(LMedS means of each action's flow, then SVD)",
    "stage 2: learn pursuit": "stage 2: learning target pursuit by Q-learning, {n} episodes "
    "from easy starts to hard ones",
    "stage 3: learn obstacle tracking": "stage 3: learning obstacle tracking, {n} episodes "
    "(avoidance takes an action outside the tracking action's category)",
    "eval: pursuit": "pursuit, {n} episodes from unseen starts",
    "eval: avoidance": "avoidance of the box or the shuttle, {n} episodes",
    "eval: coordination": "coordination (stage 4): the target past the box and the crossing "
    "shuttle, {n} episodes",
    "eval: random_pursuit": "baseline: random actions in pursuit, {n} episodes",
    "eval: random_coordination": "baseline: random actions in coordination, {n} episodes",
    "eval: pursue_only_coordination": "baseline: pursuit alone in coordination, {n} episodes",
}


def phase_line(name: str, total: int) -> str:
    """The console line a phase starts with: what it does, and which part of the evaluation."""
    text = PHASE_LINES.get(name, name).format(n=total)
    part = name.removeprefix("eval: ")
    if part != name and part in EVALUATIONS:
        return f"evaluation {EVALUATIONS.index(part) + 1} of {len(EVALUATIONS)}: {text}"
    return text


def launched(compose_file: Path) -> list[str]:
    """The services the zenoh graph starts, its router included, in the compose file's order
    (the sketch's processes and what they depend on)."""
    processes = compose.load(compose_file).processes
    service = {process: name for name, process in PROCESSES.items()}
    wanted = compose.with_dependencies(processes, list(PROCESSES.values()))
    return [service.get(n, n) for n in wanted]


@contextmanager
def _counting_ready(log: Path, advance: Callable[[int], None]) -> Iterator[None]:
    """Advance once per process the launcher reports ready in the services' log, while the
    block runs: the graph's start is the run's longest wait with nothing else to show."""
    stop = threading.Event()

    def watch() -> None:
        seen = 0
        while not stop.wait(0.25):
            try:
                lines = log.read_text().splitlines()
            except OSError:
                continue
            ready = sum(ln.startswith("[launcher] ") and ln.endswith(" is ready") for ln in lines)
            if ready > seen:
                advance(ready - seen)
                seen = ready

    thread = threading.Thread(target=watch, name="ready-count", daemon=True)
    thread.start()
    try:
        yield
    finally:
        stop.set()
        thread.join()


def execute(
    compose_file: Path,
    run_dir: Path,
    seed: int,
    budget: Budget,
    console: Console,
    in_process: bool = False,
    attach: Attach | None = None,
) -> SketchResults:
    """The whole experiment with progress bars (on a running graph with ``attach``) and a
    line per phase as it starts, so the console is never silent for long and says where the
    services' log is."""
    run_dir.mkdir(parents=True, exist_ok=True)
    columns = (
        TextColumn("{task.description:<34}"),
        BarColumn(),
        MofNCompleteColumn(),
        TimeElapsedColumn(),
    )
    with Progress(*columns, console=console) as bars, ExitStack() as stack:
        started = time.monotonic()
        if attach is not None:
            console.print(
                f"attaching to the running graph's {len(PROCESSES)} services "
                f"({', '.join(PROCESSES)}); their log is wherever they run"
            )
            ex = stack.enter_context(experimenter(compose_file, run_dir, seed, False, attach))
        elif in_process:
            services = list(PROCESSES)
            console.print(
                f"starting {len(services)} services in this process on the in-memory bus "
                f"({', '.join(services)})"
            )
            ex = stack.enter_context(experimenter(compose_file, run_dir, seed, in_process))
        else:
            services, log = launched(compose_file), run_dir / "services.log"
            console.print(
                f"starting {len(services)} services ({', '.join(services)}); their log: {log}"
            )
            task = bars.add_task("services up", total=len(services))
            with _counting_ready(log, lambda n: bars.advance(task, n)):
                ex = stack.enter_context(experimenter(compose_file, run_dir, seed, in_process))
            bars.update(task, completed=len(services))
        console.print(f"services up in {time.monotonic() - started:.0f} s")
        learning = [0.0]

        def progress(name: str, total: int) -> Callable[[int], None]:
            if total <= 0:  # a phase the budget leaves out gets no bar
                return lambda n: None
            now = time.monotonic()
            if name.startswith("stage 1"):
                learning[0] = now
            elif name.startswith("eval: ") and learning[0]:
                console.print(f"learned stages 1–3 in {now - learning[0]:.0f} s; evaluating")
                learning[0] = 0.0
            console.print(phase_line(name, total))
            task = bars.add_task(name, total=total)
            return lambda n: bars.advance(task, n)

        store = ModelStore(attach.store_dir if attach else run_dir / "models")
        results = run_sketch(ex, store, seed, budget, progress)
        console.print("evaluation done" + ("" if attach else "; stopping the services"))
    return results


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
