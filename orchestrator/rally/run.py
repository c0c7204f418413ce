"""`visuomotor run pass`: both humanoids learn everything from scratch at once (each on its own
graphs, in its own process), then the two brains play on one sim; report, figures, JSON."""

from __future__ import annotations

import json
import subprocess
import sys
import time
from datetime import datetime
from pathlib import Path
from typing import Any

from rich.console import Console
from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn

from orchestrator.rally import report
from orchestrator.rally.experiment import Play, rally_on_graph
from orchestrator.rally.learn import read_phase
from orchestrator.rally.pair import DEFAULT_PAIR, Pair
from schemas.modules import ModuleSet
from services.runtime.errors import UserError

console = Console(stderr=True)


def learn_both(
    seed: int, store_dir: Path, run_dir: Path, budget: dict[str, int], pair: Pair = DEFAULT_PAIR
) -> list[dict[str, object]]:
    """Each robot's learning (``python -m orchestrator.rally.learn``) in its own process, both
    at once; their JSON results. Their output goes to ``run_dir/learn-<robot>.log``."""
    procs = {}
    for body in pair:
        robot = body.name
        log = (run_dir / f"learn-{robot}.log").open("w")
        command = [sys.executable, "-m", "orchestrator.rally.learn", "--robot", robot]
        command += ["--spec", body.spec]
        command += ["--seed", str(seed), "--store-dir", str(store_dir)]
        command += ["--run-dir", str(run_dir / f"learn-{robot}")]
        command += [f"--{k}={v}" for k, v in budget.items()]
        command += ["--phase-file", str(run_dir / f"learn-{robot}.phase")]
        procs[robot] = (subprocess.Popen(command, stdout=log, stderr=subprocess.STDOUT), log)
    with Progress(
        TextColumn("{task.description}"), BarColumn(), TimeElapsedColumn(), console=console
    ) as progress:
        bars = {robot: progress.add_task(f"{robot} starting", total=None) for robot in procs}
        while any(p.poll() is None for p, _ in procs.values()):
            for robot, bar in bars.items():
                phase = read_phase(run_dir / f"learn-{robot}.phase")
                if phase is not None:
                    name, done, total = phase
                    progress.update(bar, description=name, completed=done, total=total)
            time.sleep(1.0)
    results = []
    for robot, (proc, log) in procs.items():
        log.close()
        lines = (run_dir / f"learn-{robot}.log").read_text().strip().splitlines()
        if proc.returncode != 0 or not lines:
            raise UserError(f"{robot}'s learning failed: see {run_dir}/learn-{robot}.log")
        results.append(json.loads(lines[-1]))
    return results


def run_pass(
    seed: int,
    models: Path | None,
    round_trips: int,
    max_sim_s: float,
    budget: dict[str, int],
    run_dir: Path | None = None,
    modules: ModuleSet = ModuleSet.learned,
    pair: Pair = DEFAULT_PAIR,
) -> tuple[Path, dict[str, Any]]:
    """Learn (unless ``models``), play ``pair`` with ``modules`` (the learned ones or the
    ``hand_set`` baseline), report; the report's path and its JSON."""
    folder = run_dir or Path("runs") / f"pass-{datetime.now():%Y%m%d-%H%M%S}-s{seed}"
    folder.mkdir(parents=True, exist_ok=True)
    learned: list[dict[str, object]] = []
    store = models
    if store is None:
        store = folder / "models"
        console.print(f"learning: both robots from scratch, logs in {folder}/learn-*.log")
        learned = learn_both(seed, store, folder, budget, pair)
    console.print(f"rally: two brains on one sim, models from {store}")
    with Progress(
        TextColumn("{task.description}"), BarColumn(), TimeElapsedColumn(), console=console
    ) as progress:
        task = progress.add_task("rally", total=max_sim_s)

        def tick(play: Play) -> None:
            rally = play.rally
            progress.update(
                task,
                completed=play.sim_s,
                description=f"rally: {rally.round_trips} round trips, "
                f"{sum(p.success for p in rally.passes)} passes, {play.sim_s:.0f} sim s",
            )

        play = rally_on_graph(seed, store, folder, round_trips, max_sim_s, tick, modules, pair)
    path = report.write(folder, play, learned, seed)
    return path, json.loads((folder / "report.json").read_text())


def where(report_path: Path) -> str:
    """The lines that tell a user where the report and the video of a run are."""
    lines = [f"report: {report_path}"]
    video = report_path.parent / "rally.mp4"
    if video.exists():
        lines.append(f"video: {video}")
    return "\n".join(lines)
