"""Rerun parts of the motion sketch's evaluation on a finished run's learned models.

Stage 2 and 3 learning takes minutes and differs from run to run more than many a change to
stage 4 moves the results; this replays the evaluation's own unseen starts (the same draws as
``visuomotor eval sketch --seed S``) with the run's stored basis and Q-tables, in process, so
one change can be measured on one set of tables (``orchestrator.sketch.run.evaluate_stored``).
Prints one JSON object last (``evaluation_summary``)::

    .venv/bin/python benchmarks/sketch_rerun.py runs/sketch-…-s1 --seed 1 --only coordination
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from orchestrator.sketch.phases import EVALUATIONS, SHUTTLE_M_S, evaluation_parts
from orchestrator.sketch.run import evaluate_stored


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("run_dir", type=Path, help="a run folder with models/ in it")
    parser.add_argument("--seed", type=int, required=True, help="the run's seed")
    parser.add_argument("--episodes", type=int, default=20)
    parser.add_argument(
        "--only",
        type=evaluation_parts,
        default=("coordination",),
        help=f"some of {', '.join(EVALUATIONS)}",
    )
    parser.add_argument(
        "--shuttle-m-s", type=float, default=SHUTTLE_M_S, help="the shuttle's speed in the starts"
    )
    args = parser.parse_args()
    try:
        summary = evaluate_stored(
            args.run_dir, args.seed, args.episodes, args.only, args.shuttle_m_s
        )
    except FileNotFoundError as exc:
        parser.error(str(exc))
    print(json.dumps({"run": str(args.run_dir), "seed": args.seed, **summary}))


if __name__ == "__main__":
    main()
