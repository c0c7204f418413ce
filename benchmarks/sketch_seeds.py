"""The motion sketch's stages 1–2 learned from scratch on several seeds, each evaluated.

One seed's figures say little about learning: in process, stage 2 learns the same table for
a seed whatever else changes, and tables differ between seeds more than most changes move
them. This learns stages 1 and 2 in process for each seed (stage 3 too with ``--tracking``,
which avoidance needs; coordination uses stage 1's basis and the pursuit table), keeps each
run's models under ``--out``, evaluates the asked parts on the seed's unseen starts, and
prints one JSON object last: per seed, and the mean success of each part::

    .venv/bin/python benchmarks/sketch_seeds.py --seeds 0,1,2,3,4 --only pursuit
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np
from rich.console import Console

from orchestrator.paths import DEFAULT_COMPOSE
from orchestrator.sketch.phases import SHUTTLE_M_S, Budget, evaluation_parts
from orchestrator.sketch.run import evaluate_stored, execute

#: The parts whose success this compares across seeds (the baselines: ``sketch_rerun.py``).
PARTS = ("pursuit", "avoidance", "coordination")


def seed_list(text: str) -> list[int]:
    """Comma-separated seeds."""
    return [int(s) for s in text.split(",")]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=seed_list, default=[0, 1, 2, 3, 4])
    parser.add_argument("--episodes", type=int, default=20)
    parser.add_argument(
        "--only", type=evaluation_parts, default=("pursuit",), help=f"some of {', '.join(PARTS)}"
    )
    parser.add_argument("--tracking", action="store_true", help="learn stage 3 too")
    parser.add_argument(
        "--shuttle-m-s", type=float, default=SHUTTLE_M_S, help="the shuttle's speed in the starts"
    )
    stamp = time.strftime("%Y%m%d-%H%M%S")
    parser.add_argument("--out", type=Path, default=Path("runs") / f"seeds-{stamp}")
    args = parser.parse_args()
    if set(args.only) - set(PARTS):
        parser.error(f"--only takes some of {', '.join(PARTS)}")
    if "avoidance" in args.only and not args.tracking:
        parser.error("avoidance runs on stage 3's table: add --tracking")
    console = Console(stderr=True)
    per_seed: dict[str, dict[str, Any]] = {}
    for seed in args.seeds:
        run_dir = args.out / f"s{seed}"
        tracking = {} if args.tracking else {"tracking_episodes": 0}
        learned = execute(
            DEFAULT_COMPOSE, run_dir, seed, Budget(eval_episodes=0, **tracking), console, True
        )
        summary = evaluate_stored(run_dir, seed, args.episodes, args.only, args.shuttle_m_s)
        per_seed[str(seed)] = {
            "svd": learned.summary()["svd"],
            "learn_wall_s": round(learned.learn_wall_s, 1),
            **{part: summary[part] for part in args.only},
        }
        print(json.dumps({"seed": seed, **per_seed[str(seed)]}), file=sys.stderr, flush=True)
    mean = {
        part: round(float(np.mean([s[part]["success_rate"] for s in per_seed.values()])), 3)
        for part in args.only
    }
    print(json.dumps({"out": str(args.out), "mean_success": mean, "seeds": per_seed}))


if __name__ == "__main__":
    main()
