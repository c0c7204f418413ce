"""`visuomotor eval approach`: its options, importable at no cost (the work loads on run)."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated

import typer

from orchestrator.options import AsJson, InProcess, Robot, check_humanoid


def register(eval_app: typer.Typer) -> None:
    """Add ``approach`` to the ``eval`` sub-app."""

    @eval_app.command("approach")
    def eval_approach(
        robot: Robot = "hoap1",
        trials: Annotated[
            int, typer.Option(min=1, help="Placements, each run by every controller.")
        ] = 20,
        seed: Annotated[
            int, typer.Option(min=0, help="Seed of the world, babbling and placements.")
        ] = 0,
        babble: Annotated[int, typer.Option(min=1, help="Walking primitives of babbling.")] = 500,
        max_primitives: Annotated[int, typer.Option(min=1, help="Primitives per trial.")] = 30,
        run_dir: Annotated[
            Path | None,
            typer.Option(
                help="Run folder (default runs/approach-<robot>-<seed>); its models are reused."
            ),
        ] = None,
        as_json: AsJson = False,
        local: InProcess = False,
    ) -> None:
        """Learn a humanoid's approach maps, then walk to the kicking position (pass paper §3.1)."""
        check_humanoid(robot, run_dir, "approach")
        from orchestrator.approach.evaluate import run

        folder = run_dir or Path("runs") / f"approach-{robot}-{seed}"
        result = run(robot, trials, seed, babble, folder, max_primitives, local)
        if not as_json:
            typer.echo(f"figures and trials in {folder}")
        typer.echo(json.dumps(result))
