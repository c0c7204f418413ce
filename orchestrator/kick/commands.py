"""`visuomotor eval kick`: its options, importable at no cost (the work loads on run)."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated

import typer

from orchestrator.options import AsJson, InProcess, Robot, check_humanoid
from services.runtime.errors import UserError


def register(eval_app: typer.Typer) -> None:
    """Add ``kick`` to the ``eval`` sub-app."""

    @eval_app.command("kick")
    def eval_kick(
        robot: Robot = "hoap1",
        trials: Annotated[
            int, typer.Option(min=1, help="Unseen pole placements, each kicked by every module.")
        ] = 20,
        learn_trials: Annotated[int, typer.Option(min=1, help="Kicks to learn from.")] = 30,
        seed: Annotated[
            int, typer.Option(min=0, help="Seed of the world, exploration and placements.")
        ] = 0,
        run_dir: Annotated[
            Path | None, typer.Option(help="Run folder (default runs/kick-<robot>-<seed>).")
        ] = None,
        as_json: AsJson = False,
        local: InProcess = False,
    ) -> None:
        """Learn a humanoid's kick net from its own kicks, then kick at poles (pass paper §3.2)."""
        check_humanoid(robot, run_dir, "kick")
        from orchestrator.kick.evaluate import run

        folder = run_dir or Path("runs") / f"kick-{robot}-{seed}"
        if folder.exists() and any(folder.iterdir()):
            raise UserError(f"--run-dir {folder} is not empty: a kick run learns from scratch")
        result = run(robot, trials, learn_trials, seed, folder, local)
        if not as_json:
            typer.echo(f"figures and kicks in {folder}")
        typer.echo(json.dumps(result))
