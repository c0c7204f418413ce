"""`visuomotor eval kick`: a humanoid learns its kick net from its own kicks at a pole, then kicks
at unseen poles with the net and with two baselines on the same placements; figures and one
JSON object.

The graph is the compose file's one-humanoid processes on the kick layout, over zenoh (or in
this process with ``--in-process``), as for the approach. The learning curve is the robot's own
error in its view (pass paper Fig. 10b); hits, misses and speeds are the referee's.
"""

from __future__ import annotations

import json
import math
import statistics
import time
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from rich.progress import Progress

from orchestrator.approach.evaluate import rig_on_graph
from orchestrator.approach.experiment import Rig
from orchestrator.kick.experiment import (
    ARRIVAL_M_S,
    KickPlacement,
    KickTrial,
    kick_trial,
    learning_placements,
    random_kick_placement,
)

LAYOUT = "kick"
BASELINES = {"zero": "kick_zero", "geometric": "kick_geometric"}


def learn_kicks(
    rig: Rig, placements: list[KickPlacement], progress: Progress
) -> tuple[list[KickTrial], float]:
    """One ``kick_learn`` trial per placement (the net learns after each); the wall time."""
    started = time.monotonic()
    task = progress.add_task(f"{rig.robot} learning to kick", total=len(placements))
    trials = []
    for i, placement in enumerate(placements):
        trials.append(kick_trial(rig, "kick_learn", placement, i, learn=True))
        progress.advance(task)
    return trials, time.monotonic() - started


def curve_figure(trials: list[KickTrial], robot: str, path: Path) -> None:
    """Fig. 10b: the robot's own error between the pole and the kicked ball, per trial."""
    errors = [t.error_px for t in trials]
    fig, ax = plt.subplots(figsize=(6, 3.5))
    ax.plot(range(1, len(errors) + 1), errors, "o-", ms=3)
    ax.axhline(20.0, color="grey", lw=0.8, ls="--", label="20 px")
    ax.set_xlabel("trial")
    ax.set_ylabel("error in the robot's view [px]")
    ax.set_title(f"{robot}: kick learning curve", fontsize=9)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def traces_figure(
    trials: list[KickTrial], size_px: tuple[int, int], robot: str, path: Path
) -> None:
    """Fig. 11: kicked-ball traces in the robot's view, compensated (solid) and as seen."""
    fig, ax = plt.subplots(figsize=(6, 4.5))
    for i, trial in enumerate(trials):
        colour = plt.get_cmap("viridis")(i / max(len(trials) - 1, 1))
        points, seen = trial.trace.points_px, trial.trace.seen_px
        if len(points):
            ax.plot(*points.T, "-", color=colour, lw=1.2)
            ax.plot(*seen.T, ":", color=colour, lw=0.8)
        if trial.decision is not None and "pole_x_px" in trial.decision.values:
            values = trial.decision.values
            ax.plot(values["pole_x_px"], values["pole_y_px"], "s", color=colour, ms=5)
    ax.set_xlim(0, size_px[0])
    ax.set_ylim(size_px[1], 0)
    ax.set_title(f"{robot}: ball traces (solid: self-motion out, dotted: as seen; ■ pole)")
    ax.title.set_fontsize(9)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def summary(trials: list[KickTrial]) -> dict[str, object]:
    """Hit rate, median miss and the speeds at the pole of a set of judged kicks."""
    verdicts = [t.verdict for t in trials if t.verdict is not None]
    misses = [v.miss_m for v in verdicts] or [math.nan]
    speeds = sorted(v.speed_m_s for v in verdicts if v.reached) or [math.nan]
    return {
        "hit_rate": round(sum(v.hit for v in verdicts) / max(len(trials), 1), 3),
        "median_error_m": round(statistics.median(misses), 3),
        "speed_at_pole_m_s": [
            round(speeds[0], 3),
            round(statistics.median(speeds), 3),
            round(speeds[-1], 3),
        ],
        "in_speed_range": sum(
            ARRIVAL_M_S[0] <= v.speed_m_s <= ARRIVAL_M_S[1] for v in verdicts if v.hit
        ),
        "falls": sum(t.fell for t in trials),
    }


def run(
    robot: str, trials: int, learn_trials: int, seed: int, run_dir: Path, local: bool = False
) -> dict[str, object]:
    """Learn from ``learn_trials`` kicks, then kick at ``trials`` unseen poles, every module."""
    placements = learning_placements(np.random.default_rng([seed, 0]), learn_trials)
    unseen = np.random.default_rng([seed, 1])
    tests = [random_kick_placement(unseen) for _ in range(trials)]
    results: dict[str, list[KickTrial]] = {}
    with rig_on_graph(robot, seed, run_dir, local, LAYOUT) as (rig, description):
        camera = description.camera
        with Progress(transient=True) as progress:
            learned, learn_wall_s = learn_kicks(rig, placements, progress)
            for name, module in {"kick": "kick", **BASELINES}.items():
                task = progress.add_task(f"{robot} {name}", total=trials)
                results[name] = []
                for i, placement in enumerate(tests):
                    index = learn_trials + i
                    results[name].append(kick_trial(rig, module, placement, index, learn=False))
                    progress.advance(task)
        restarts = rig.restarts.summary()
    run_dir.mkdir(parents=True, exist_ok=True)
    curve_figure(learned, robot, run_dir / f"kick_curve_{robot}.png")
    size = (camera.width_px, camera.height_px)
    traces_figure(learned[-8:], size, robot, run_dir / f"kick_traces_{robot}.png")
    with (run_dir / f"kicks_{robot}.jsonl").open("w") as handle:
        for name, done in [("kick_learn", learned), *results.items()]:
            for t in done:
                v = t.verdict
                row = {"module": name, "ended": t.ended, "fell": t.fell, "error_px": t.error_px}
                row |= {"ball_xy_m": t.placement.ball_xy_m, "pole_xy_m": t.placement.pole_xy_m}
                row |= {"params": None if t.decision is None else t.decision.params}
                row |= {} if v is None else {"miss_m": v.miss_m, "speed_m_s": v.speed_m_s}
                row |= {} if v is None else {"hit": v.hit, "verdict": v.detail}
                handle.write(json.dumps(row) + "\n")
    ours = summary(results["kick"])
    return {
        "robot": robot,
        "learning_curve_px": [
            None if math.isnan(t.error_px) else round(t.error_px, 1) for t in learned
        ],
        **ours,
        "baselines": {name: summary(results[name]) for name in BASELINES},
        "learn_wall_s": round(learn_wall_s, 1),
        "restarts": restarts,
    }
