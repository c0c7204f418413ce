"""`visuomotor eval trap`: its settings, importable at no cost (the work loads on run)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Annotated

import typer

from orchestrator.options import Robot, Seed, register_eval


@dataclass(frozen=True)
class TrapSettings:
    """What one trap evaluation learns from and runs; each field is an ``eval`` option."""

    robot: Robot = "hoap1"
    trials: Annotated[
        int, typer.Option(min=1, help="Unseen rolls within reach, each met by every module.")
    ] = 40
    unreachable: Annotated[
        int, typer.Option(min=0, help="Unseen rolls beyond reach, to be recognised.")
    ] = 10
    learn_rolls: Annotated[int, typer.Option(min=1, help="Rolls watched to learn.")] = 40
    seed: Seed = 0


def register(eval_app: typer.Typer) -> None:
    """Add ``trap`` to the ``eval`` sub-app."""
    register_eval(
        eval_app,
        "trap",
        TrapSettings,
        "orchestrator.trap.evaluate",
        "Learn a humanoid's trap predictor from rolled balls, then trap (pass paper §3.3).",
        fresh=True,
    )
