"""Faults survived: brain services and the router killed (SIGKILL) during a zenoh run.

For the motion sketch and a humanoid's approach (the short budgets of ``determinism.py``) this
runs the zenoh graph while a killer kills ``--kills`` random brain processes and ``--router-kills``
times the router, a few seconds apart; the launcher restarts them and the experimenter runs
each cut step again. Each run is compared with an uninterrupted in-process run of the same
seed (the same bytes as an uninterrupted zenoh run, ``determinism.py``): the newest version of
every stored model, the eval JSON and the episode log, wall times and restart counts aside.
One JSON object last, per run: ``finished``, ``same_as_uninterrupted``, ``models_lost`` (stored
versions that no longer verify), the kills done and what differed::

    .venv/bin/python benchmarks/faults.py --seed 3
"""

from __future__ import annotations

import argparse
import json
import os
import random
import signal
import sys
import tempfile
import threading
import time
from pathlib import Path

from orchestrator.golden import approach, differences, sketch
from services.runtime.model_store import QUARANTINE, ModelStore

BRAINS = {
    "sketch": ("vision", "learner", "qlearner"),
    "approach": ("vision", "learner", "selector"),
}


def _processes(endpoint: str) -> dict[str, list[int]]:
    """The pids of this run's services (by the router endpoint in their environment)."""
    found: dict[str, list[int]] = {}
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            environ = (entry / "environ").read_bytes().split(b"\0")
            argv = (entry / "cmdline").read_bytes().split(b"\0")
        except OSError:
            continue
        if f"VM_ZENOH_ENDPOINT={endpoint}".encode() not in environ or len(argv) < 3:
            continue
        words = [a.decode(errors="replace") for a in argv]
        if Path(words[1]).name == "visuomotor":  # python …/visuomotor SERVICE …
            found.setdefault(words[2], []).append(int(entry.name))
    return found


class Killer(threading.Thread):
    """Kills random brains and the router of the run on ``endpoint`` every ``period_s``."""

    def __init__(self, brains: tuple[str, ...], kills: int, router_kills: int, period_s: float):
        super().__init__(daemon=True)
        plan = ["router"] * router_kills + [""] * kills
        random.Random(0).shuffle(plan)
        self.plan, self.brains, self.period_s = plan, brains, period_s
        self.done: list[str] = []
        self.stop = threading.Event()
        self.rng = random.Random(1)

    def run(self) -> None:
        """Each kill once its process is up (a busy machine starts services slowly)."""
        plan = list(self.plan)
        name = ""
        while plan and not self.stop.wait(self.period_s):
            name = name or plan[0] or self.rng.choice(self.brains)
            pids = _processes(os.environ.get("VM_ZENOH_ENDPOINT", "")).get(name, [])
            if pids:
                os.kill(max(pids), signal.SIGKILL)
                self.done.append(name)
                plan.pop(0)
                name = ""


def models_lost(run_dir: Path) -> int:
    """Models with no version that verifies, and versions the store moved aside as bad."""
    root = run_dir / "models"
    store = ModelStore(root)
    models = [m for r in root.iterdir() for m in r.iterdir() if m.name != "datasets"]
    missing = sum(store.latest(m.parent.name, m.name) is None for m in models)
    bad = [f for f in root.rglob(f"{QUARANTINE}/*") if not f.name.endswith(".sha256")]
    return missing + len(bad)


def newest(found: dict[str, object]) -> dict[str, object]:
    """The fingerprint with each model's newest version only (a cut step saves again, so an
    interrupted run stores more versions), and the datasets."""
    models = found["models"]
    assert isinstance(models, dict)
    kept: dict[str, str] = {}
    for name in sorted(n for n in models if not n.endswith(".sha256")):
        folder, _, _ = name.rpartition("/")
        kept[name if folder.endswith("datasets") else folder] = models[name]
    return {**found, "models": kept}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seed", type=int, default=3)
    parser.add_argument("--scenarios", default="sketch,approach-hoap1")
    parser.add_argument("--kills", type=int, default=10)
    parser.add_argument("--router-kills", type=int, default=3)
    parser.add_argument("--period-s", type=float, default=6.0)
    args = parser.parse_args()
    runs = {"sketch": sketch, **{f"approach-{r}": approach(r) for r in ("hoap1", "hoap2")}}
    report: list[dict[str, object]] = []
    with tempfile.TemporaryDirectory() as tmp:
        for scenario in args.scenarios.split(","):
            one = runs[scenario]
            reference = newest(one(args.seed, Path(tmp) / f"{scenario}-reference", True))
            killer = Killer(
                BRAINS[scenario.split("-")[0]], args.kills, args.router_kills, args.period_s
            )
            killer.start()
            run_dir = Path(tmp) / f"{scenario}-killed"
            started = time.monotonic()
            finished, diff, error = False, [], ""
            try:
                cut = newest(one(args.seed, run_dir, False))
                finished = True
                eval_ = cut["eval"]
                assert isinstance(eval_, dict)
                eval_.pop("restarts", None)
                ref_eval = reference["eval"]
                assert isinstance(ref_eval, dict)
                ref_eval.pop("restarts", None)
                diff = differences(reference, cut)
            except Exception as exc:  # the run's failure is the measurement
                error = f"{type(exc).__name__}: {exc}"[:300]
            killer.stop.set()
            killer.join()
            report.append(
                {
                    "scenario": scenario,
                    "finished": finished,
                    "same_as_uninterrupted": finished and not diff,
                    "models_lost": models_lost(run_dir) if (run_dir / "models").exists() else -1,
                    "kills": {n: killer.done.count(n) for n in sorted(set(killer.done))},
                    "wall_s": round(time.monotonic() - started, 1),
                    "differences": diff[:10],
                    "error": error,
                }
            )
            print(json.dumps(report[-1]), file=sys.stderr, flush=True)
    print(json.dumps({"seed": args.seed, "runs": report}))


if __name__ == "__main__":
    main()
