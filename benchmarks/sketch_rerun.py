"""Rerun parts of the motion sketch's evaluation on a finished run's learned models.

Stage 2 and 3 learning takes minutes and differs from run to run more than many a change to
stage 4 moves the results; this replays the evaluation's own unseen starts (the same draws as
``visuomotor eval sketch --seed S``) with the run's stored basis and Q-tables, in process, so
one change can be measured on one set of tables. Nothing is learned and the run is not
written to (its models are copied). Prints one JSON object last (``evaluation_summary``)::

    .venv/bin/python benchmarks/sketch_rerun.py runs/sketch-…-s1 --seed 1 --only coordination
"""

from __future__ import annotations

import argparse
import json
import shutil
import tempfile
from pathlib import Path

from orchestrator.sketch.experiment import Experimenter
from orchestrator.sketch.phases import EVALUATIONS, Budget, evaluate, evaluation_summary
from orchestrator.sketch.run import ROBOT, WORLD, SketchGraph
from services.learner.service import BASIS_MODEL
from services.runtime.model_store import ModelStore


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("run_dir", type=Path, help="a run folder with models/ in it")
    parser.add_argument("--seed", type=int, required=True, help="the run's seed")
    parser.add_argument("--episodes", type=int, default=20)
    parser.add_argument(
        "--only", default="coordination", help=f"comma-separated parts of {', '.join(EVALUATIONS)}"
    )
    args = parser.parse_args()
    only = tuple(args.only.split(","))
    unknown = set(only) - set(EVALUATIONS)
    if unknown:
        parser.error(f"unknown parts {sorted(unknown)}; known: {', '.join(EVALUATIONS)}")
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        shutil.copytree(args.run_dir / "models", work / "models")
        if ModelStore(work / "models").latest(ROBOT, BASIS_MODEL) is None:
            parser.error(f"{args.run_dir} has no {BASIS_MODEL} model")
        graph = SketchGraph(work, args.seed)
        wall_s: dict[str, float] = {}
        try:
            ex = Experimenter(graph.orchestrator, WORLD, ROBOT, pump=graph.pump)
            budget = Budget(eval_episodes=args.episodes)
            quiet = lambda name, total: lambda n: None  # noqa: E731
            evaluation = evaluate(ex, args.seed, budget, quiet, only, wall_s)
        finally:
            graph.close()
    summary = {"run": str(args.run_dir), "seed": args.seed, **evaluation_summary(evaluation)}
    print(json.dumps({**summary, "wall_s": {k: round(v, 1) for k, v in wall_s.items()}}))


if __name__ == "__main__":
    main()
