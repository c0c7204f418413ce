"""`visuomotor eval trap`: a humanoid learns where its traps stop a ball and when and where
rolled balls arrive, then traps unseen rolls with the predictor and with the fixed-line
baseline on the same rolls; figures and one JSON object.

The graph is the compose file's one-humanoid processes on the kick layout, over zenoh (or in
this process with ``--in-process``), as for the approach and the kick.
"""

from __future__ import annotations

import json
import statistics
import time
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from rich.progress import Progress

from orchestrator.approach.evaluate import rig_on_graph
from orchestrator.approach.experiment import ExperimentError, Rig
from orchestrator.trap.experiment import (
    TrapTrial,
    calibrate,
    random_rolls,
    roll_ball,
    trap_trial,
)
from schemas.commands import RobotDescription
from services.models.names import TRAP_MODEL
from services.models.trap_predictor import TrapPredictor
from services.runtime.model_store import ModelStore

LAYOUT = "kick"
MODULES = {"trap": "trap", "fixed_line": "trap_fixed_line"}


def max_reach_m(description: RobotDescription) -> float:
    """The traps' largest reach, as the robot's description gives it."""
    return min(p.params[0].max for p in description.primitives if p.module == "trap")


def learn_traps(
    rig: Rig, reach: float, rolls: int, seed: int, progress: Progress
) -> tuple[dict[str, float], float]:
    """Calibrate, watch ``rolls`` rolls, train; the training report's metrics and wall time."""
    started = time.monotonic()
    calibrate(rig, reach)
    task = progress.add_task(f"{rig.robot} watching rolls", total=rolls)
    for i, roll in enumerate(random_rolls(np.random.default_rng([seed, 0]), reach, rolls)):
        roll_ball(rig, roll)
        rig.ask("trap_watch", 10 + i)
        progress.advance(task)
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


def _spread(values: list[float]) -> dict[str, float | None]:
    if not values:
        return {"median": None, "p90": None}
    return {
        "median": round(statistics.median(values), 3),
        "p90": round(float(np.percentile(values, 90)), 3),
    }


def summary(trials: list[TrapTrial]) -> dict[str, object]:
    """Success over the reachable rolls; unreachable ones recognised; errors at 0.6 s."""
    reachable = [t for t in trials if t.roll.reachable]
    others = [t for t in trials if not t.roll.reachable]
    return {
        "success_rate": round(sum(t.success for t in reachable) / max(len(reachable), 1), 3),
        "rolls": len(reachable),
        "unreachable_recognised": sum(t.ended == "unreachable" for t in others),
        "unreachable_rolls": len(others),
        "falls": sum(t.fell for t in trials),
        "dt_error_s": _spread([t.dt_error_s for t in reachable if t.dt_error_s is not None]),
        "dx_error_m": _spread([t.dx_error_m for t in reachable if t.dx_error_m is not None]),
    }


def run(
    robot: str,
    trials: int,
    learn_rolls: int,
    unreachable: int,
    seed: int,
    run_dir: Path,
    local: bool = False,
) -> dict[str, object]:
    """Learn from ``learn_rolls`` rolls, then trap ``trials`` unseen reachable rolls and
    ``unreachable`` others with every module."""
    results: dict[str, list[TrapTrial]] = {}
    with rig_on_graph(robot, seed, run_dir, local, LAYOUT) as (rig, description):
        camera, reach = description.camera, max_reach_m(description)
        with Progress(transient=True) as progress:
            metrics, learn_wall_s = learn_traps(rig, reach, learn_rolls, seed, progress)
            store = ModelStore(run_dir / "models")
            predictor = store.latest(robot, TRAP_MODEL, TrapPredictor.from_bytes)
            assert predictor is not None
            rolls = random_rolls(np.random.default_rng([seed, 1]), reach, trials, unreachable)
            for name, module in MODULES.items():
                task = progress.add_task(f"{robot} {name}", total=len(rolls))
                results[name] = []
                for i, roll in enumerate(rolls):
                    trial = trap_trial(rig, module, roll, i, predictor.reach)
                    results[name].append(trial)
                    progress.advance(task)
        restarts = rig.restarts.summary()
    run_dir.mkdir(parents=True, exist_ok=True)
    errors_figure(results["trap"], robot, run_dir / f"trap_errors_{robot}.png")
    with (run_dir / f"traps_{robot}.jsonl").open("w") as handle:
        for name, done in results.items():
            for t in done:
                row = {"module": name, "ended": t.ended, "success": t.success, "fell": t.fell}
                row |= {"verdict": t.verdict, "reachable": t.roll.reachable}
                row |= {"start_xy_m": t.roll.start_xy_m, "speed_m_s": t.roll.speed_m_s}
                row |= {"aim_y_m": t.roll.aim_y_m, "dt_error_s": t.dt_error_s}
                row |= {"dx_error_m": t.dx_error_m}
                row |= {"chosen": [(d.chosen, d.params) for d in t.decisions if d.chosen]}
                handle.write(json.dumps(row) + "\n")
    ours = summary(results["trap"])
    return {
        "robot": robot,
        **ours,
        "baselines": {"fixed_line": summary(results["fixed_line"])},
        "predictor": {k: round(v, 3) for k, v in metrics.items()},
        "learn_wall_s": round(learn_wall_s, 1),
        "camera": f"{camera.width_px}x{camera.height_px}",
        "restarts": restarts,
    }
