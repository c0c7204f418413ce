"""`visuomotor eval approach`: its settings, importable at no cost (the work loads on run)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Annotated

import typer

from orchestrator.options import Robot, Seed, register_eval


@dataclass(frozen=True)
class ApproachSettings:
    """What one approach evaluation learns from and runs; each field is an ``eval`` option."""

    robot: Robot = "hoap1"
    trials: Annotated[
        int, typer.Option(min=1, help="Placements, each run by every controller.")
    ] = 20
    seed: Seed = 0
    babble: Annotated[int, typer.Option(min=1, help="Walking primitives of babbling.")] = 500
    max_primitives: Annotated[int, typer.Option(min=1, help="Primitives per trial.")] = 30


def register(eval_app: typer.Typer) -> None:
    """Add ``approach`` to the ``eval`` sub-app."""
    register_eval(
        eval_app,
        "approach",
        ApproachSettings,
        "orchestrator.approach.evaluate",
        "Learn a humanoid's approach maps, then walk to the kicking position (pass paper §3.1);\n"
        "a run folder whose store has maps is evaluated without learning again.",
    )
