"""`visuomotor eval kick`: a humanoid learns its kick net from its own kicks at a pole, then kicks
at unseen poles with the net and with two baselines on the same placements; figures and one
JSON object.

The graph is the compose file's one-humanoid processes on the kick layout, over zenoh (or in
this process with ``--in-process``), as for the approach. The learning curve is the robot's own
error in its view (pass paper Fig. 10b); hits, misses and speeds are the referee's.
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
from orchestrator.approach.experiment import Rig
from orchestrator.kick.commands import KickSettings
from orchestrator.kick.experiment import (
    KickPlacement,
    KickTrial,
    kick_trial,
    learning_placements,
    random_kick_placement,
)
from orchestrator.kick.results import KickRow, KickScore, KickSummary, learning_curve_px
from orchestrator.scenario import compare, each, write_rows

LAYOUT = "kick"
LEARNED = "kick"
BASELINES = {"zero": "kick_zero", "geometric": "kick_geometric"}
MODULES = {LEARNED: "kick", **BASELINES}


def learn_kicks(
    rig: Rig, placements: list[KickPlacement], progress: Progress
) -> tuple[list[KickTrial], float]:
    """One ``kick_learn`` trial per placement (the net learns after each); the wall time."""
    started = time.monotonic()

    def trial(placement: KickPlacement, index: int) -> KickTrial:
        return kick_trial(rig, "kick_learn", placement, index, learn=True)

    trials = each(f"{rig.robot} learning to kick", placements, trial, progress)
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


def run(settings: KickSettings, run_dir: Path, local: bool = False) -> dict[str, object]:
    """Learn from ``learn_trials`` kicks, then kick at ``trials`` unseen poles, every module."""
    robot, seed, learn_trials = settings.robot, settings.seed, settings.learn_trials
    placements = learning_placements(np.random.default_rng([seed, 0]), learn_trials)
    unseen = np.random.default_rng([seed, 1])
    tests = [random_kick_placement(unseen) for _ in range(settings.trials)]
    with rig_on_graph(robot, seed, run_dir, local, LAYOUT) as (rig, description):
        camera = description.camera

        def trial(module: str, placement: KickPlacement, index: int) -> KickTrial:
            return kick_trial(rig, module, placement, index, learn=False)

        with Progress(transient=True) as progress:
            learned, learn_wall_s = learn_kicks(rig, placements, progress)
            results = compare(robot, MODULES, tests, trial, progress, first_index=learn_trials)
        restarts = rig.restarts.summary()
    run_dir.mkdir(parents=True, exist_ok=True)
    curve_figure(learned, robot, run_dir / f"kick_curve_{robot}.png")
    size = (camera.width_px, camera.height_px)
    traces_figure(learned[-8:], size, robot, run_dir / f"kick_traces_{robot}.png")
    logged = [("kick_learn", learned), *results.items()]
    rows = [KickRow.of(name, t) for name, done in logged for t in done]
    write_rows(run_dir / f"kicks_{robot}.jsonl", rows)
    summary = KickSummary(
        robot=robot,
        learning_curve_px=learning_curve_px(learned),
        **KickScore.of(results[LEARNED]).model_dump(),
        baselines={name: KickScore.of(results[name]) for name in BASELINES},
        learn_wall_s=round(learn_wall_s, 1),
        restarts=restarts,
    )
    return summary.model_dump()
