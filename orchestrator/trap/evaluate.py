"""`visuomotor eval trap`: a humanoid learns where its traps stop a ball and when and where
rolled balls arrive, then traps unseen rolls with the predictor and with the fixed-line
baseline on the same rolls; figures and one JSON object.

The graph is the compose file's one-humanoid processes on the kick layout, over zenoh (or in
this process with ``--in-process``), as for the approach and the kick.
"""

from __future__ import annotations

import time
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from rich.progress import Progress

from orchestrator.approach.evaluate import rig_on_graph
from orchestrator.approach.experiment import ExperimentError, Rig
from orchestrator.scenario import compare, each, write_rows
from orchestrator.trap.commands import TrapSettings
from orchestrator.trap.experiment import (
    Roll,
    TrapTrial,
    calibrate,
    random_rolls,
    roll_ball,
    trap_trial,
)
from orchestrator.trap.results import TrapRow, TrapScore, TrapSummary
from schemas.commands import RobotDescription
from services.models.names import TRAP_MODEL
from services.models.trap_predictor import TrapPredictor
from services.runtime.model_store import ModelStore

LAYOUT = "kick"
LEARNED = "trap"
MODULES = {LEARNED: "trap", "fixed_line": "trap_fixed_line"}


def max_reach_m(description: RobotDescription) -> float:
    """The traps' largest reach, as the robot's description gives it."""
    return min(p.params[0].max for p in description.primitives if p.module == "trap")


def learn_traps(
    rig: Rig, reach: float, rolls: int, seed: int, progress: Progress
) -> tuple[dict[str, float], float]:
    """Calibrate, watch ``rolls`` rolls, train; the training report's metrics and wall time."""
    started = time.monotonic()
    calibrate(rig, reach)

    def watch(roll: Roll, episode: int) -> None:
        roll_ball(rig, roll)
        rig.ask("trap_watch", episode)

    watched = random_rolls(np.random.default_rng([seed, 0]), reach, rolls)
    each(f"{rig.robot} watching rolls", watched, watch, progress, first_index=10)
    report = rig.ask("trap_train", 10 + rolls, seed=seed)
    if report.reason != "trained":
        raise ExperimentError(f"the learner did not train its trap predictor: {report.reason}")
    rig.wait(lambda: any(m.model_name == TRAP_MODEL for m in rig.models), "the trap predictor")
    return dict(report.metrics), time.monotonic() - started


def errors_figure(trials: list[TrapTrial], robot: str, path: Path) -> None:
    """Fig. 13: |Δx| and |Δt| of every prediction against the time left before arrival."""
    rows = np.array([e for t in trials for e in t.errors]).reshape(-1, 3)
    fig, (ax_x, ax_t) = plt.subplots(1, 2, figsize=(9, 3.5))
    ax_x.plot(rows[:, 0], rows[:, 2], ".", ms=3)
    ax_x.set_ylabel("|Δx| at the feet [m]")
    ax_t.plot(rows[:, 0], rows[:, 1], ".", ms=3, color="tab:orange")
    ax_t.set_ylabel("|Δt| [s]")
    for ax in (ax_x, ax_t):
        ax.set_xlabel("time left before arrival [s]")
        ax.invert_xaxis()
    fig.suptitle(f"{robot}: trap predictor errors against the time left", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def run(settings: TrapSettings, run_dir: Path, local: bool = False) -> dict[str, object]:
    """Learn from ``learn_rolls`` rolls, then trap ``trials`` unseen reachable rolls and
    ``unreachable`` others with every module."""
    robot, seed = settings.robot, settings.seed
    with rig_on_graph(robot, seed, run_dir, local, LAYOUT) as (rig, description):
        camera, reach = description.camera, max_reach_m(description)
        with Progress(transient=True) as progress:
            metrics, learn_wall_s = learn_traps(rig, reach, settings.learn_rolls, seed, progress)
            store = ModelStore(run_dir / "models")
            predictor = store.latest(robot, TRAP_MODEL, TrapPredictor.from_bytes)
            assert predictor is not None
            calibration = predictor.reach
            rolls = random_rolls(
                np.random.default_rng([seed, 1]), reach, settings.trials, settings.unreachable
            )

            def trial(module: str, roll: Roll, index: int) -> TrapTrial:
                return trap_trial(rig, module, roll, index, calibration)

            results = compare(robot, MODULES, rolls, trial, progress)
        restarts = rig.restarts.summary()
    run_dir.mkdir(parents=True, exist_ok=True)
    errors_figure(results[LEARNED], robot, run_dir / f"trap_errors_{robot}.png")
    rows = [TrapRow.of(name, t) for name, done in results.items() for t in done]
    write_rows(run_dir / f"traps_{robot}.jsonl", rows)
    summary = TrapSummary(
        robot=robot,
        **TrapScore.of(results[LEARNED]).model_dump(),
        baselines={name: TrapScore.of(done) for name, done in results.items() if name != LEARNED},
        predictor={k: round(v, 3) for k, v in metrics.items()},
        learn_wall_s=round(learn_wall_s, 1),
        camera=f"{camera.width_px}x{camera.height_px}",
        restarts=restarts,
    )
    return summary.model_dump()
