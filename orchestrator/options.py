"""Options and checks the humanoid ``eval`` commands share (importable at no cost)."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from services.runtime.errors import UserError

Robot = Annotated[str, typer.Option(help="hoap1 or hoap2 (a spec in sim/robots/).")]
AsJson = Annotated[bool, typer.Option("--json", help="Print only the JSON object.")]
InProcess = Annotated[
    bool,
    typer.Option("--in-process", help="The same services in this process, on the in-memory bus."),
]


def check_humanoid(robot: str, run_dir: Path | None, what: str) -> None:
    """UserError unless ``robot`` is a humanoid and ``run_dir`` (if given) can be a folder."""
    from sim.spec import load

    if run_dir is not None and run_dir.exists() and not run_dir.is_dir():
        raise UserError(f"--run-dir {run_dir} is a file; give a folder (new or a run's)")
    if load(robot).kind != "humanoid":
        raise UserError(f"--robot {robot}: the {what} is for a humanoid (hoap1, hoap2)")
