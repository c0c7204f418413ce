"""`visuomotor run pass`: its options, importable at no cost (the work loads on run)."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated

import typer

from orchestrator.options import AsJson, Seed
from orchestrator.rally import pair
from schemas.modules import ModuleSet
from services.runtime.errors import UserError

Robots = Annotated[
    str,
    typer.Option(
        help="The two robots, comma-separated: spec names in sim/robots/ or spec files; "
        "the first kicks first."
    ),
]


def register(run_app: typer.Typer, eval_app: typer.Typer) -> None:
    """Add ``pass`` to the ``run`` and the ``eval`` sub-apps."""

    @eval_app.command("pass")
    def eval_pass(
        seeds: Annotated[str, typer.Option(help="Comma-separated seeds, e.g. 0,1,2,3,4.")] = "0",
        round_trips: Annotated[int, typer.Option(min=1, help="End a rally after these.")] = 30,
        max_sim_s: Annotated[
            float, typer.Option(min=1.0, help="End a rally after this much sim time.")
        ] = 600.0,
        swap: Annotated[
            bool, typer.Option(help="Also rally with the two robots' maps swapped.")
        ] = True,
        baseline: Annotated[
            bool, typer.Option(help="Also rally with the hand-set modules (no learned maps).")
        ] = True,
        out_dir: Annotated[Path, typer.Option(help="Where each seed's run goes.")] = Path(
            "runs/eval-pass"
        ),
        learned: Annotated[
            Path | None,
            typer.Option(help="Rally on an earlier eval's models (DIR/s<seed>/models)."),
        ] = None,
        robots: Robots = pair.DEFAULT,
    ) -> None:
        """Both humanoids learn from scratch and rally, on every seed; one JSON object last."""
        bodies = pair.parse(robots)
        try:
            chosen = [int(s) for s in seeds.split(",") if s.strip()]
        except ValueError:
            raise UserError(
                f"--seeds {seeds!r}: give comma-separated integers, e.g. 0,1,2"
            ) from None
        if not chosen:
            raise UserError("--seeds: give at least one seed, e.g. 0,1,2")
        from orchestrator.rally.evaluate import run

        budget = {"babble": 500, "kicks": 30, "rolls": 40}
        comparisons = ("swapped_maps",) * swap + ("hand_set",) * baseline
        found = run(chosen, round_trips, max_sim_s, budget, out_dir, comparisons, learned, bodies)
        typer.echo(json.dumps(found))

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
        modules: Annotated[
            ModuleSet, typer.Option(help="The learned modules, or the hand-set baseline.")
        ] = ModuleSet.learned,
        robots: Robots = pair.DEFAULT,
        as_json: AsJson = False,
    ) -> None:
        """Both humanoids learn from scratch at once, then pass the ball to each other."""
        bodies = pair.parse(robots)
        if models is not None and not models.is_dir():
            raise UserError(f"--models {models}: no such model store (a folder)")
        from orchestrator.rally.run import run_pass, where

        budget = {"babble": babble, "kicks": kicks, "rolls": rolls}
        path, result = run_pass(
            seed, models, round_trips, max_sim_s, budget, run_dir, modules, bodies
        )
        if not as_json:
            typer.echo(where(path))
        typer.echo(json.dumps(result["rally"]))
