"""Options and steps the humanoid ``eval`` commands share (importable at no cost)."""

from __future__ import annotations

import json
from collections.abc import Callable
from pathlib import Path
from typing import Annotated

import typer

from services.runtime.errors import UserError

Robot = Annotated[str, typer.Option(help="hoap1 or hoap2 (a spec in sim/robots/).")]
Seed = Annotated[int, typer.Option(min=0, help="Seed of the world, the learning and the trials.")]
RunDir = Annotated[
    Path | None, typer.Option(help="Run folder (default runs/<scenario>-<robot>-<seed>).")
]
AsJson = Annotated[bool, typer.Option("--json", help="Print only the JSON object.")]
InProcess = Annotated[
    bool,
    typer.Option("--in-process", help="The same services in this process, on the in-memory bus."),
]


def run_humanoid_eval(
    scenario: str,
    robot: str,
    seed: int,
    run_dir: Path | None,
    as_json: bool,
    work: Callable[[Path], dict[str, object]],
    fresh: bool = False,
) -> None:
    """Check the robot and the folder, run ``work`` in it, print its JSON object last.

    ``fresh``: the scenario learns from scratch, so a folder with anything in it is refused.
    """
    from sim.spec import load

    if run_dir is not None and run_dir.exists() and not run_dir.is_dir():
        raise UserError(f"--run-dir {run_dir} is a file; give a folder (new or a run's)")
    if load(robot).kind != "humanoid":
        raise UserError(f"--robot {robot}: the {scenario} is for a humanoid (hoap1, hoap2)")
    folder = run_dir or Path("runs") / f"{scenario}-{robot}-{seed}"
    if fresh and folder.exists() and any(folder.iterdir()):
        raise UserError(f"--run-dir {folder} is not empty: a {scenario} run learns from scratch")
    result = work(folder)
    if not as_json:
        typer.echo(f"figures and trials in {folder}")
    typer.echo(json.dumps(result))
