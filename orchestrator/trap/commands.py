"""`visuomotor eval trap`: its options, importable at no cost (the work loads on run)."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated

import typer

from orchestrator.options import AsJson, InProcess, Robot, check_humanoid
from services.runtime.errors import UserError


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
        seed: Annotated[int, typer.Option(min=0, help="Seed of the world and the rolls.")] = 0,
        run_dir: Annotated[
            Path | None, typer.Option(help="Run folder (default runs/trap-<robot>-<seed>).")
        ] = None,
        as_json: AsJson = False,
        local: InProcess = False,
    ) -> None:
        """Learn a humanoid's trap predictor from rolled balls, then trap (pass paper §3.3)."""
        check_humanoid(robot, run_dir, "trap")
        from orchestrator.trap.evaluate import run

        folder = run_dir or Path("runs") / f"trap-{robot}-{seed}"
        if folder.exists() and any(folder.iterdir()):
            raise UserError(f"--run-dir {folder} is not empty: a trap run learns from scratch")
        result = run(robot, trials, learn_rolls, unreachable, seed, folder, local)
        if not as_json:
            typer.echo(f"figures and rolls in {folder}")
        typer.echo(json.dumps(result))
