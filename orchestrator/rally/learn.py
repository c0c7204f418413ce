"""Everything one humanoid learns before the pass, from scratch, into one model store: its
approach maps (the approach layout), then its kick net and trap predictor (the kick layout),
each on its own one-humanoid graph as the ``eval`` commands run them."""

from __future__ import annotations

import json
import time
from pathlib import Path

import numpy as np
from rich.progress import Progress

from orchestrator.approach.evaluate import rig_on_graph
from orchestrator.approach.experiment import learn
from orchestrator.kick.evaluate import learn_kicks
from orchestrator.kick.experiment import learning_placements
from orchestrator.kick.results import learning_curve_px
from orchestrator.trap.evaluate import learn_traps, max_reach_m


class PhaseFile(Progress):
    """A progress display that also keeps its newest task in a small JSON file, so that the
    process that started this one can show each robot's phase (``run pass``)."""

    def __init__(self, path: Path | None) -> None:
        super().__init__(transient=True, refresh_per_second=2)
        self.path = path

    def refresh(self) -> None:
        super().refresh()
        if self.path is None or not self.tasks:
            return
        task = self.tasks[-1]
        phase = {"phase": task.description, "done": task.completed, "total": task.total}
        self.path.write_text(json.dumps(phase))


def read_phase(path: Path) -> tuple[str, float, float | None] | None:
    """What a learning process last wrote to its phase file: the phase, how far, of how many
    (None before it wrote one)."""
    try:
        found = json.loads(path.read_text())
        total = found["total"]
        return str(found["phase"]), float(found["done"]), None if total is None else float(total)
    except (FileNotFoundError, json.JSONDecodeError, KeyError, TypeError, ValueError):
        return None


def learn_humanoid(
    robot: str,
    seed: int,
    store_dir: Path,
    run_dir: Path,
    babble: int = 500,
    kicks: int = 30,
    rolls: int = 40,
    local: bool = False,
    phase_file: Path | None = None,
    spec: str = "",
) -> dict[str, object]:
    """Approach maps, kick net and trap predictor of ``robot`` (its ``spec`` where it is not
    ``sim/robots/<robot>.toml``) into ``store_dir``; what each took. The graphs' logs go to
    ``run_dir``; the running phase to ``phase_file``."""
    started = time.monotonic()
    with PhaseFile(phase_file) as progress:
        task = progress.add_task(f"{robot} babbling", total=None)
        with rig_on_graph(
            robot, seed, run_dir / "approach", local, "approach", store_dir, spec
        ) as (rig, _):
            samples, approach_s = learn(rig, babble, seed)
        progress.remove_task(task)
        with rig_on_graph(robot, seed, run_dir / "kick", local, "kick", store_dir, spec) as (
            rig,
            description,
        ):
            placements = learning_placements(np.random.default_rng([seed, 0]), kicks)
            learned, kick_s = learn_kicks(rig, placements, progress)
            trap, trap_s = learn_traps(rig, max_reach_m(description), rolls, seed, progress)
    return {
        "robot": robot,
        "samples": samples,
        "kick_curve_px": learning_curve_px(learned),
        "trap_predictor": {k: round(v, 3) for k, v in trap.items()},
        "learn_wall_s": {
            "approach": round(approach_s, 1),
            "kick": round(kick_s, 1),
            "trap": round(trap_s, 1),
            "total": round(time.monotonic() - started, 1),
        },
    }


def main() -> None:
    """``python -m orchestrator.rally.learn``: one humanoid's learning, its JSON printed last."""
    import argparse
    import json

    parser = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    parser.add_argument("--robot", required=True)
    parser.add_argument("--spec", default="", help="Its spec, if not sim/robots/ROBOT.toml.")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--store-dir", type=Path, required=True)
    parser.add_argument("--run-dir", type=Path, required=True)
    parser.add_argument("--babble", type=int, default=500)
    parser.add_argument("--kicks", type=int, default=30)
    parser.add_argument("--rolls", type=int, default=40)
    parser.add_argument("--phase-file", type=Path, help="Where the running phase is kept.")
    args = parser.parse_args()
    result = learn_humanoid(
        args.robot,
        args.seed,
        args.store_dir,
        args.run_dir,
        args.babble,
        args.kicks,
        args.rolls,
        phase_file=args.phase_file,
        spec=args.spec,
    )
    print(json.dumps(result))


if __name__ == "__main__":
    main()
