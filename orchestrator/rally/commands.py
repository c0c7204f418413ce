"""`visuomotor run pass`: its options, importable at no cost (the work loads on run)."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated

import typer

from orchestrator.options import AsJson, Seed
from services.runtime.errors import UserError


def register(run_app: typer.Typer) -> None:
    """Add ``pass`` to the ``run`` sub-app."""

    @run_app.command("pass")
    def run_pass_command(
        seed: Seed = 0,
        models: Annotated[
            Path | None,
            typer.Option(help="A model store with both robots' models: play without learning."),
        ] = None,
        round_trips: Annotated[int, typer.Option(min=1, help="End the rally after these.")] = 20,
        max_sim_s: Annotated[
            float, typer.Option(min=1.0, help="End the rally after this much sim time.")
        ] = 600.0,
        babble: Annotated[int, typer.Option(min=1, help="Walking primitives of babbling.")] = 500,
        kicks: Annotated[int, typer.Option(min=1, help="Kicks to learn from.")] = 30,
        rolls: Annotated[int, typer.Option(min=1, help="Rolls watched to learn.")] = 40,
        run_dir: Annotated[Path | None, typer.Option(help="Run folder.")] = None,
        as_json: AsJson = False,
    ) -> None:
        """Both humanoids learn from scratch at once, then pass the ball to each other."""
        if models is not None and not models.is_dir():
            raise UserError(f"--models {models}: no such model store (a folder)")
        from orchestrator.rally.run import run_pass

        budget = {"babble": babble, "kicks": kicks, "rolls": rolls}
        path, result = run_pass(seed, models, round_trips, max_sim_s, budget, run_dir)
        if not as_json:
            typer.echo(f"report: {path}")
        typer.echo(json.dumps(result["rally"]))
