"""`visuomotor eval kick`: its options, importable at no cost (the work loads on run)."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from orchestrator.options import AsJson, InProcess, Robot, RunDir, Seed, run_humanoid_eval


def register(eval_app: typer.Typer) -> None:
    """Add ``kick`` to the ``eval`` sub-app."""

    @eval_app.command("kick")
    def eval_kick(
        robot: Robot = "hoap1",
        trials: Annotated[
            int, typer.Option(min=1, help="Unseen pole placements, each kicked by every module.")
        ] = 20,
        learn_trials: Annotated[int, typer.Option(min=1, help="Kicks to learn from.")] = 30,
        seed: Seed = 0,
        run_dir: RunDir = None,
        as_json: AsJson = False,
        local: InProcess = False,
    ) -> None:
        """Learn a humanoid's kick net from its own kicks, then kick at poles (pass paper §3.2)."""

        def work(folder: Path) -> dict[str, object]:
            from orchestrator.kick.evaluate import run

            return run(robot, trials, learn_trials, seed, folder, local)

        run_humanoid_eval("kick", robot, seed, run_dir, as_json, work, fresh=True)
