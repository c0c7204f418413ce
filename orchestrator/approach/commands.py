"""`visuomotor eval approach`: its options, importable at no cost (the work loads on run)."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from orchestrator.options import AsJson, InProcess, Robot, RunDir, Seed, run_humanoid_eval


def register(eval_app: typer.Typer) -> None:
    """Add ``approach`` to the ``eval`` sub-app."""

    @eval_app.command("approach")
    def eval_approach(
        robot: Robot = "hoap1",
        trials: Annotated[
            int, typer.Option(min=1, help="Placements, each run by every controller.")
        ] = 20,
        seed: Seed = 0,
        babble: Annotated[int, typer.Option(min=1, help="Walking primitives of babbling.")] = 500,
        max_primitives: Annotated[int, typer.Option(min=1, help="Primitives per trial.")] = 30,
        run_dir: RunDir = None,
        as_json: AsJson = False,
        local: InProcess = False,
    ) -> None:
        """Learn a humanoid's approach maps, then walk to the kicking position (pass paper §3.1);
        a run folder whose store has maps is evaluated without learning again."""

        def work(folder: Path) -> dict[str, object]:
            from orchestrator.approach.evaluate import run

            return run(robot, trials, seed, babble, folder, max_primitives, local)

        run_humanoid_eval("approach", robot, seed, run_dir, as_json, work)
