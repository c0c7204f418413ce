"""`visuomotor eval approach`: its options, importable at no cost (the work loads on run)."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated

import typer

from services.runtime.errors import UserError


def register(eval_app: typer.Typer) -> None:
    """Add ``approach`` to the ``eval`` sub-app."""

    @eval_app.command("approach")
    def eval_approach(
        robot: Annotated[
            str, typer.Option(help="hoap1 or hoap2 (a spec in sim/robots/).")
        ] = "hoap1",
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
        as_json: Annotated[
            bool, typer.Option("--json", help="Print only the JSON object.")
        ] = False,
        local: Annotated[
            bool,
            typer.Option(
                "--in-process", help="The same services in this process, on the in-memory bus."
            ),
        ] = False,
    ) -> None:
        """Learn a humanoid's approach maps, then walk to the kicking position (pass paper §3.1)."""
        from sim.spec import load

        if run_dir is not None and run_dir.exists() and not run_dir.is_dir():
            raise UserError(f"--run-dir {run_dir} is a file; give a folder (new or a run's)")
        if load(robot).kind != "humanoid":
            raise UserError(f"--robot {robot}: the approach is for a humanoid (hoap1, hoap2)")
        from orchestrator.approach.evaluate import run

        folder = run_dir or Path("runs") / f"approach-{robot}-{seed}"
        result = run(robot, trials, seed, babble, folder, max_primitives, local)
        if not as_json:
            typer.echo(f"figures and trials in {folder}")
        typer.echo(json.dumps(result))
