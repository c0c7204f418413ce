"""Same seed, same bytes: the zenoh graph against the in-process graph, quiet and saturated.

For each scenario (the motion sketch; the approach of each humanoid) this learns and evaluates
with short budgets three times: in process (the reference), over zenoh on a quiet machine,
and over zenoh beside a CPU hog (``--hogs`` busy-loop processes). Each zenoh run is compared
with the reference: the sha256 of every file in its model store (models and datasets), and
its eval JSON and per-episode (or per-trial) log with wall times left out. One JSON object
last, with ``"identical"`` for every comparison (scenario × robot × load) and what differed::

    .venv/bin/python benchmarks/determinism.py --seed 3
"""

from __future__ import annotations

import argparse
import json
import multiprocessing
import sys
import tempfile
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from orchestrator.golden import RUNS, differences


def _spin() -> None:
    while True:
        pass


@contextmanager
def hog(processes: int) -> Iterator[None]:
    """``processes`` busy loops beside the run."""
    loops = [multiprocessing.Process(target=_spin, daemon=True) for _ in range(processes)]
    for loop in loops:
        loop.start()
    try:
        yield
    finally:
        for loop in loops:
            loop.kill()
            loop.join()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seed", type=int, default=3)
    parser.add_argument(
        "--scenarios", default="sketch,approach-hoap1,approach-hoap2", help="comma-separated"
    )
    parser.add_argument("--loads", default="idle,hog", help="zenoh runs: idle, hog or both")
    parser.add_argument("--hogs", type=int, default=2, help="busy-loop processes of the hog")
    args = parser.parse_args()
    comparisons: list[dict[str, object]] = []
    with tempfile.TemporaryDirectory() as tmp:
        for scenario in args.scenarios.split(","):
            robot, one = RUNS[scenario]
            started = time.monotonic()
            reference = one(args.seed, Path(tmp) / f"{scenario}-in-process", True)
            reference_s = time.monotonic() - started
            for load in args.loads.split(","):
                started = time.monotonic()
                with hog(args.hogs if load == "hog" else 0):
                    other = one(args.seed, Path(tmp) / f"{scenario}-zenoh-{load}", False)
                diff = differences(reference, other)
                comparisons.append(
                    {
                        "scenario": scenario.split("-")[0],
                        "robot": robot,
                        "load": f"{args.hogs} busy loops" if load == "hog" else "idle",
                        "identical": not diff,
                        "models": len(other["models"]),  # type: ignore[arg-type]
                        "wall_s": {
                            "in_process": round(reference_s, 1),
                            "zenoh": round(time.monotonic() - started, 1),
                        },
                        "differences": diff[:10],
                    }
                )
                print(json.dumps(comparisons[-1]), file=sys.stderr, flush=True)
    print(
        json.dumps(
            {
                "seed": args.seed,
                "identical": all(c["identical"] for c in comparisons),
                "comparisons": comparisons,
            }
        )
    )


if __name__ == "__main__":
    main()
