"""`visuomotor eval trap`: its options, importable at no cost (the work loads on run)."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from orchestrator.options import AsJson, InProcess, Robot, RunDir, Seed, run_humanoid_eval


def register(eval_app: typer.Typer) -> None:
    """Add ``trap`` to the ``eval`` sub-app."""

    @eval_app.command("trap")
    def eval_trap(
        robot: Robot = "hoap1",
        trials: Annotated[
            int, typer.Option(min=1, help="Unseen rolls within reach, each met by every module.")
        ] = 40,
        unreachable: Annotated[
            int, typer.Option(min=0, help="Unseen rolls beyond reach, to be recognised.")
        ] = 10,
        learn_rolls: Annotated[int, typer.Option(min=1, help="Rolls watched to learn.")] = 40,
        seed: Seed = 0,
        run_dir: RunDir = None,
        as_json: AsJson = False,
        local: InProcess = False,
    ) -> None:
        """Learn a humanoid's trap predictor from rolled balls, then trap (pass paper §3.3)."""

        def work(folder: Path) -> dict[str, object]:
            from orchestrator.trap.evaluate import run

            return run(robot, trials, learn_rolls, unreachable, seed, folder, local)

        run_humanoid_eval("trap", robot, seed, run_dir, as_json, work, fresh=True)
