"""`visuomotor eval pass`: on each seed, both robots learn from scratch and rally; then two
comparison rallies on the same seed: the two robots' learned maps swapped (each robot with the
other's), to see how much each body needs its own maps, and the hand-set baseline (no
learned maps). One JSON object, printed last. With ``learned``, the rallies use the models an
earlier evaluation learned (``<learned>/s<seed>/models``) instead of learning again."""

from __future__ import annotations

import json
import shutil
import statistics
from pathlib import Path
from typing import Any

from orchestrator.rally.experiment import rally_on_graph
from orchestrator.rally.pair import DEFAULT_PAIR, Pair, names
from orchestrator.rally.run import run_pass
from schemas.modules import ModuleSet
from services.runtime.errors import UserError


def swapped_store(store: Path, out: Path, robots: tuple[str, str]) -> Path:
    """A copy of ``store`` in which each robot's folder holds the other robot's models."""
    if out.exists():
        shutil.rmtree(out)
    first, second = robots
    for mine, theirs in ((first, second), (second, first)):
        shutil.copytree(store / theirs, out / mine)
    return out


def _table(per_seed: list[dict[str, Any]]) -> dict[str, Any]:
    trips = [int(r["round_trips"]) for r in per_seed]
    return {
        "per_seed": per_seed,
        "round_trips_min": min(trips),
        "round_trips_median": statistics.median(trips),
    }


def run(
    seeds: list[int],
    round_trips: int,
    max_sim_s: float,
    budget: dict[str, int],
    out_dir: Path,
    comparisons: tuple[str, ...] = ("swapped_maps", "hand_set"),
    learned: Path | None = None,
    pair: Pair = DEFAULT_PAIR,
) -> dict[str, object]:
    """Learn (or take ``learned``'s models) and rally ``pair`` on every seed, then each
    comparison rally; the per-seed tables (each seed's row also in its folder's ``eval.json``
    as soon as it is done)."""
    per_seed: list[dict[str, Any]] = []
    others: dict[str, list[dict[str, Any]]] = {name: [] for name in comparisons}
    for seed in seeds:
        folder = out_dir / f"s{seed}"
        models = None if learned is None else learned / f"s{seed}" / "models"
        if models is not None and not all((models / robot).is_dir() for robot in names(pair)):
            raise UserError(f"--learned {learned}: no models of both robots in {models}")
        _, report = run_pass(seed, models, round_trips, max_sim_s, budget, folder, pair=pair)
        rally: dict[str, Any] = {"seed": seed} | dict(report["rally"])
        if report["learned"]:
            rally["learn_wall_s"] = max(r["learn_wall_s"]["total"] for r in report["learned"])
        per_seed.append(rally)
        for name in comparisons:
            swapped = name == "swapped_maps"
            store = models or folder / "models"
            if swapped:
                store = swapped_store(store, folder / "swapped-models", names(pair))
            modules = ModuleSet.learned if swapped else ModuleSet.hand_set
            play = rally_on_graph(
                seed, store, folder / name, round_trips, max_sim_s, modules=modules, pair=pair
            )
            others[name].append({"seed": seed} | play.rally.summary())
        mine = {name: found[-1] for name, found in others.items()}
        (folder / "eval.json").write_text(json.dumps({"rally": rally, "baselines": mine}))
    return _table(per_seed) | {"baselines": {n: _table(r) for n, r in others.items()}}
