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
import hashlib
import json
import multiprocessing
import sys
import tempfile
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path

from rich.console import Console

from orchestrator.approach.commands import ApproachSettings
from orchestrator.approach.evaluate import run as approach_run
from orchestrator.paths import DEFAULT_COMPOSE
from orchestrator.sketch.phases import Budget
from orchestrator.sketch.run import execute
from services.runtime.model_store import QUARANTINE

#: Short budgets: enough of every phase to exercise it, small enough for minutes per run.
SKETCH_BUDGET = Budget(
    wander_actions=100,
    pursuit_episodes=4,
    pursuit_min_s=3.0,
    pursuit_max_s=6.0,
    tracking_episodes=2,
    tracking_min_s=3.0,
    tracking_max_s=4.0,
    eval_episodes=1,
    pursuit_eval_s=6.0,
    avoid_eval_s=3.0,
    coordinate_eval_s=6.0,
)
APPROACH = {"trials": 2, "babble": 24, "max_primitives": 6}
WALL_KEYS = ("wall_s", "learn_wall_s")
"""What a run may differ in: how long it took."""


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


def _without_wall(value: object) -> object:
    if isinstance(value, dict):
        return {k: _without_wall(v) for k, v in value.items() if k not in WALL_KEYS}
    if isinstance(value, list):
        return [_without_wall(v) for v in value]
    return value


def fingerprint(run_dir: Path, result: dict[str, object], log_name: str) -> dict[str, object]:
    """What must be the same: every stored file's sha256, the eval JSON, the episode log."""
    store = run_dir / "models"
    files = {
        str(p.relative_to(store)): hashlib.sha256(p.read_bytes()).hexdigest()
        for p in sorted(store.rglob("*"))
        if p.is_file() and QUARANTINE not in p.parts and not p.name.startswith(".tmp-")
    }
    log = run_dir / log_name
    lines = log.read_text().splitlines() if log.exists() else []
    return {
        "models": files,
        "eval": _without_wall(result),
        "log": [_without_wall(json.loads(line)) for line in lines],
    }


def differences(reference: dict[str, object], other: dict[str, object]) -> list[str]:
    """Where ``other`` differs from ``reference``, one line each (at most a few per part)."""
    out: list[str] = []
    ref_models, models = reference["models"], other["models"]
    assert isinstance(ref_models, dict) and isinstance(models, dict)
    for name in sorted(set(ref_models) | set(models)):
        if ref_models.get(name) != models.get(name):
            out.append(f"model {name}: {ref_models.get(name)} vs {models.get(name)}")
    if reference["eval"] != other["eval"]:
        out.append(f"eval: {json.dumps(reference['eval'])} vs {json.dumps(other['eval'])}")
    ref_log, log = reference["log"], other["log"]
    assert isinstance(ref_log, list) and isinstance(log, list)
    if len(ref_log) != len(log):
        out.append(f"log: {len(ref_log)} vs {len(log)} entries")
    for i, (a, b) in enumerate(zip(ref_log, log, strict=False)):
        if a != b:
            out.append(f"log entry {i}: {json.dumps(a)[:300]} vs {json.dumps(b)[:300]}")
            break
    return out


def sketch(seed: int, run_dir: Path, in_process: bool) -> dict[str, object]:
    """The motion sketch's short run; its fingerprint."""
    console = Console(stderr=True, quiet=True)
    results = execute(DEFAULT_COMPOSE, run_dir, seed, SKETCH_BUDGET, console, in_process)
    return fingerprint(run_dir, results.summary(), "episodes.jsonl")


def approach(robot: str) -> Callable[[int, Path, bool], dict[str, object]]:
    """A humanoid's short approach run; its fingerprint."""

    def one(seed: int, run_dir: Path, in_process: bool) -> dict[str, object]:
        settings = ApproachSettings(robot, seed=seed, **APPROACH)
        result = approach_run(settings, run_dir, local=in_process)
        return fingerprint(run_dir, result, f"trials_{robot}.jsonl")

    return one


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seed", type=int, default=3)
    parser.add_argument(
        "--scenarios", default="sketch,approach-hoap1,approach-hoap2", help="comma-separated"
    )
    parser.add_argument("--loads", default="idle,hog", help="zenoh runs: idle, hog or both")
    parser.add_argument("--hogs", type=int, default=2, help="busy-loop processes of the hog")
    args = parser.parse_args()
    runs: dict[str, tuple[str, Callable[[int, Path, bool], dict[str, object]]]] = {
        "sketch": ("mobile", sketch),
        "approach-hoap1": ("hoap1", approach("hoap1")),
        "approach-hoap2": ("hoap2", approach("hoap2")),
    }
    comparisons: list[dict[str, object]] = []
    with tempfile.TemporaryDirectory() as tmp:
        for scenario in args.scenarios.split(","):
            robot, one = runs[scenario]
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
