"""`visuomotor eval kick`: its settings, importable at no cost (the work loads on run)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Annotated

import typer

from orchestrator.options import Robot, Seed, register_eval


@dataclass(frozen=True)
class KickSettings:
    """What one kick evaluation learns from and runs; each field is an ``eval`` option."""

    robot: Robot = "hoap1"
    trials: Annotated[
        int, typer.Option(min=1, help="Unseen pole placements, each kicked by every module.")
    ] = 20
    learn_trials: Annotated[int, typer.Option(min=1, help="Kicks to learn from.")] = 30
    seed: Seed = 0


def register(eval_app: typer.Typer) -> None:
    """Add ``kick`` to the ``eval`` sub-app."""
    register_eval(
        eval_app,
        "kick",
        KickSettings,
        "orchestrator.kick.evaluate",
        "Learn a humanoid's kick net from its own kicks, then kick at poles (pass paper §3.2).",
        fresh=True,
    )
