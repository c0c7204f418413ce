"""`visuomotor eval pass`: on each seed, both robots learn from scratch and rally; then the same
rally with the two robots' learned maps swapped (hoap1 with hoap2's and the reverse), to see
how much each body needs its own maps. One JSON object, printed last."""

from __future__ import annotations

import shutil
import statistics
from pathlib import Path
from typing import Any

from orchestrator.rally.experiment import ROBOTS, rally_on_graph
from orchestrator.rally.run import run_pass


def swapped_store(store: Path, out: Path) -> Path:
    """A copy of ``store`` in which each robot's folder holds the other robot's models."""
    if out.exists():
        shutil.rmtree(out)
    first, second = ROBOTS
    for mine, theirs in ((first, second), (second, first)):
        shutil.copytree(store / theirs, out / mine)
    return out


def run(
    seeds: list[int],
    round_trips: int,
    max_sim_s: float,
    budget: dict[str, int],
    out_dir: Path,
    swap: bool = True,
) -> dict[str, object]:
    """Learn and rally on every seed (and the swapped rally); the per-seed table."""
    per_seed: list[dict[str, Any]] = []
    for seed in seeds:
        folder = out_dir / f"s{seed}"
        _, report = run_pass(seed, None, round_trips, max_sim_s, budget, folder)
        rally: dict[str, Any] = dict(report["rally"])
        rally["seed"] = seed
        rally["learn_wall_s"] = max(r["learn_wall_s"]["total"] for r in report["learned"])
        if swap:
            store = swapped_store(folder / "models", folder / "swapped-models")
            play = rally_on_graph(seed, store, folder / "swapped", round_trips, max_sim_s)
            rally["swapped_maps"] = play.rally.summary()
        per_seed.append(rally)
    trips = [int(r["round_trips"]) for r in per_seed]
    return {
        "per_seed": per_seed,
        "round_trips_min": min(trips),
        "round_trips_median": statistics.median(trips),
    }
