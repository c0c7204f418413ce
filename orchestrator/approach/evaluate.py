"""`visuomotor eval approach`: learn (or load) a humanoid's maps, then approach from random
placements with the selector and with both baselines on the same placements; figures and one
JSON object.

The graph is the compose file's approach processes (sim, vision, learner and selector of one
humanoid) on a private zenoh router (:mod:`orchestrator.zenoh_graph`); with ``--in-process`` the
same service adapters run in this process on the in-memory bus
(:mod:`orchestrator.approach.graph`). A seed gives the same maps and figures either way
(``benchmarks/determinism.py``).
"""

from __future__ import annotations

import contextlib
from collections.abc import Iterator
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from rich.progress import Progress

from orchestrator.approach.commands import ApproachSettings
from orchestrator.approach.experiment import (
    ExperimentError,
    Placement,
    Rig,
    Trial,
    approach_trial,
    learn,
    random_placement,
)
from orchestrator.approach.graph import PROCESSES, WORLD, in_process, variables
from orchestrator.approach.results import ApproachRow, ApproachSummary
from orchestrator.paths import DEFAULT_COMPOSE
from orchestrator.scenario import compare, write_rows
from orchestrator.zenoh_graph import zenoh_graph
from schemas.commands import RobotDescription
from services.models.approach_maps import ApproachMaps
from services.models.names import MAPS_MODEL
from services.runtime.model_store import ModelStore

LEARNED = "approach"
MODULES = {
    LEARNED: "approach",
    "random": "approach_random",
    "proportional": "approach_proportional",
}


def som_figure(maps: ApproachMaps, path: Path) -> None:
    """Fig. 6: which primitives can generate each node's flow, one panel per primitive."""
    fig, axes = plt.subplots(2, (len(maps.primitives) + 1) // 2, figsize=(12, 6), squeeze=False)
    for k, (ax, name) in enumerate(zip(axes.ravel(), maps.primitives, strict=False)):
        ax.imshow(maps.m[:, :, k], cmap="Greens", vmin=0, vmax=1)
        ax.set_title(f"{name} ({int(maps.m[:, :, k].sum())} nodes)", fontsize=9)
        ax.set_xticks([])
        ax.set_yticks([])
    fig.suptitle("m_ij on the 15×15 SOM of (r, Δr): node → primitives that produced it")
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def error_figure(maps: ApproachMaps, path: Path) -> None:
    """Held-out forward-net error per primitive, against predicting the mean flow."""
    names = [p for p in maps.primitives if f"forward_err_px/{p}" in maps.metrics]
    x = np.arange(len(names))
    fig, ax = plt.subplots(figsize=(8, 4))
    ax.bar(x - 0.2, [maps.metrics[f"forward_err_px/{p}"] for p in names], 0.4, label="f^i")
    ax.bar(x + 0.2, [maps.metrics[f"forward_mean_err_px/{p}"] for p in names], 0.4, label="mean Δr")
    ax.set_xticks(x, names, rotation=20, fontsize=8)
    ax.set_ylabel("held-out error of Δr [px]")
    ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def trajectory_figure(
    trial: Trial, maps: ApproachMaps, size_px: tuple[float, float], path: Path
) -> None:
    """Fig. 7: the ball's and the receiver's image positions after each primitive."""
    fig, ax = plt.subplots(figsize=(6, 4.5))
    for track, label, colour in (
        (trial.ball_track_px, "ball", "tab:orange"),
        (trial.receiver_track_px, "receiver", "goldenrod"),
    ):
        if track:
            xy = np.array(track)
            ax.plot(xy[:, 0], xy[:, 1], "o-", color=colour, label=label, ms=3)
    ax.plot(*maps.kick_targets_px.T, "kx", ms=10, label="kicking positions")
    ax.axvline(size_px[0] / 2, color="grey", lw=0.8, ls="--")
    ax.set_xlim(0, size_px[0])
    ax.set_ylim(size_px[1], 0)
    ax.set_title(f"{trial.module}: {trial.primitives} primitives, {trial.ended}", fontsize=9)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


@contextlib.contextmanager
def rig_on_graph(
    robot: str,
    seed: int,
    run_dir: Path,
    local: bool,
    layout: str = "approach",
    store_dir: Path | None = None,
    spec: str = "",
) -> Iterator[tuple[Rig, RobotDescription]]:
    """The experimenter's rig on the zenoh graph (or the in-process one) of one humanoid on
    ``layout`` (its ``spec`` where it is not ``sim/robots/<robot>.toml``), and the humanoid's
    description; the models go to ``store_dir`` (default ``run_dir/models``)."""
    store_dir = store_dir or run_dir / "models"
    if local:
        with in_process(robot, seed, store_dir, layout, spec) as graph:
            description = graph.core.description(robot)
            height = description.camera.height_px
            yield Rig(graph.orchestrator, WORLD, robot, graph.pump, height), description
        return
    env = variables(robot, seed, store_dir, layout, spec)
    with zenoh_graph(DEFAULT_COMPOSE, run_dir, WORLD, robot, PROCESSES, env) as node:
        description = node.robot_description()
        height = description.camera.height_px
        yield Rig(node, WORLD, robot, lambda: node.spin_once(0.02), height), description


def run(settings: ApproachSettings, run_dir: Path, local: bool = False) -> dict[str, object]:
    """Learn unless the run folder's store has maps, then every controller on every placement."""
    robot, seed = settings.robot, settings.seed
    store = ModelStore(run_dir / "models")
    with rig_on_graph(robot, seed, run_dir, local) as (rig, description):
        camera = description.camera
        samples, learn_wall_s = 0, 0.0
        stored = store.latest(robot, MAPS_MODEL, ApproachMaps.from_bytes)
        if stored is None:
            samples, learn_wall_s = learn(rig, settings.babble, seed)
        maps = stored or store.latest(robot, MAPS_MODEL, ApproachMaps.from_bytes)
        if maps is None:
            raise ExperimentError(f"the learner stored no {MAPS_MODEL}")
        samples = samples or int(maps.metrics.get("samples", 0))
        rig.own = maps.own_body
        rng = np.random.default_rng(seed + 1)
        placements = [random_placement(rng) for _ in range(settings.trials)]

        def trial(module: str, placement: Placement, index: int) -> Trial:
            return approach_trial(rig, module, placement, settings.max_primitives, index)

        with Progress(transient=True) as progress:
            results = compare(robot, MODULES, placements, trial, progress)
        restarts = rig.restarts.summary()
    ours = results[LEARNED]
    run_dir.mkdir(parents=True, exist_ok=True)
    som_figure(maps, run_dir / f"som_{robot}.png")
    error_figure(maps, run_dir / f"forward_error_{robot}.png")
    best = next((t for t in ours if t.success), ours[0])
    size = (float(camera.width_px), float(camera.height_px))
    trajectory_figure(best, maps, size, run_dir / f"trajectory_{robot}.png")
    rows = [ApproachRow.of(name, t) for name, done in results.items() for t in done]
    write_rows(run_dir / f"trials_{robot}.jsonl", rows)
    summary = ApproachSummary.of(robot, results, LEARNED, samples, learn_wall_s, restarts)
    return summary.model_dump()
