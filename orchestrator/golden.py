"""The golden runs: short-budget learning of each scenario in process, and the sha256 of every
file it stores, committed in ``orchestrator/golden.json``.

The same seed and code give the same bytes on one machine however the services are deployed
(``benchmarks/determinism.py``); the golden file says what they are, so a behaviour change shows
as a changed fixture in its commit, and a user's machine can be checked against it
(``visuomotor doctor --golden``; ``python -m orchestrator.golden --write`` makes the file).
"""

from __future__ import annotations

import argparse
import hashlib
import json
import platform
import tempfile
from collections.abc import Callable, Mapping
from importlib import metadata
from pathlib import Path
from typing import Any

from rich.console import Console

from orchestrator.approach.commands import ApproachSettings
from orchestrator.approach.evaluate import run as approach_run
from orchestrator.paths import DEFAULT_COMPOSE
from orchestrator.provenance import cpu_model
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


Run = Callable[[int, Path, bool], dict[str, object]]
"""A scenario's short run: (seed, run folder, in process) to its fingerprint."""


def approach(robot: str) -> Run:
    """A humanoid's short approach run; its fingerprint."""

    def one(seed: int, run_dir: Path, in_process: bool) -> dict[str, object]:
        settings = ApproachSettings(robot, seed=seed, **APPROACH)
        result = approach_run(settings, run_dir, local=in_process)
        return fingerprint(run_dir, result, f"trials_{robot}.jsonl")

    return one


#: Each golden scenario: its robot and its short run.
RUNS: dict[str, tuple[str, Run]] = {
    "sketch": ("mobile", sketch),
    "approach-hoap1": ("hoap1", approach("hoap1")),
    "approach-hoap2": ("hoap2", approach("hoap2")),
}
SEED = 3
FIXTURE = Path(__file__).with_name("golden.json")
#: The packages whose versions the fixture records beside the files.
PACKAGES = ("torch", "numpy", "opencv-python-headless", "pybullet", "eclipse-zenoh", "msgpack")


def learn(scenarios: list[str] | None = None, seed: int = SEED) -> dict[str, dict[str, str]]:
    """Each scenario's stored files and their sha256, learned in process now."""
    found = {}
    with tempfile.TemporaryDirectory() as tmp:
        for scenario in scenarios or list(RUNS):
            _, run = RUNS[scenario]
            models = run(seed, Path(tmp) / scenario, True)["models"]
            assert isinstance(models, dict)
            found[scenario] = models
    return found


def environment() -> dict[str, str]:
    """What made the bytes: the packages' versions, the CPU and the kernels torch picked on it."""
    import torch

    versions = {name: metadata.version(name) for name in PACKAGES}
    return versions | {
        "python": platform.python_version(),
        "cpu": cpu_model(),
        "torch_cpu_capability": torch.backends.cpu.get_cpu_capability(),
    }


def changed_files(reference: Mapping[str, str], files: Mapping[str, str]) -> list[str]:
    """The files whose sha256 differs between two stores, or that only one of them has."""
    return sorted(f for f in set(reference) | set(files) if reference.get(f) != files.get(f))


def compare(found: dict[str, dict[str, str]], fixture: Mapping[str, Any]) -> dict[str, list[str]]:
    """Per scenario, the stored files whose sha256 differs from the fixture's (or is missing)."""
    golden = fixture["scenarios"]
    return {scenario: changed_files(golden[scenario], files) for scenario, files in found.items()}


def load() -> dict[str, Any]:
    """The committed fixture: its seed, what made it, each scenario's files and sha256."""
    fixture: dict[str, Any] = json.loads(FIXTURE.read_text())
    return fixture


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--write", action="store_true", help="learn and write the fixture")
    args = parser.parse_args()
    found = learn()
    if args.write:
        fixture = {"seed": SEED, "made_with": environment(), "scenarios": found}
        FIXTURE.write_text(json.dumps(fixture, indent=1, sort_keys=True) + "\n")
        print(FIXTURE)
        return
    print(json.dumps(compare(found, load())))


if __name__ == "__main__":
    main()
