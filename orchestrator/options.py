"""Options and steps the humanoid ``eval`` commands share (importable at no cost)."""

from __future__ import annotations

import dataclasses
import importlib
import inspect
import json
from collections.abc import Callable
from pathlib import Path
from typing import Annotated, Any, Protocol, TypeVar, get_type_hints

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


class HumanoidSettings(Protocol):
    """What every humanoid scenario's settings name: the robot and the seed."""

    @property
    def robot(self) -> str: ...

    @property
    def seed(self) -> int: ...


Settings = TypeVar("Settings", bound=HumanoidSettings)


def _shared_options(
    *, run_dir: RunDir = None, as_json: AsJson = False, local: InProcess = False
) -> None:
    """The options every humanoid ``eval`` command has after its scenario's own."""


def register_eval(
    eval_app: typer.Typer,
    scenario: str,
    settings: type[Settings],
    evaluate: str,
    help: str,
    fresh: bool = False,
) -> None:
    """Add ``eval <scenario>``: one option per field of the ``settings`` dataclass (each field
    annotated with its typer option), then the run folder, ``--json`` and ``--in-process``.

    The command checks the robot and the folder, then calls module ``evaluate``'s
    ``run(settings, folder, local)`` (imported only then: it loads the work).
    """
    hints = get_type_hints(settings, include_extras=True)
    keyword = inspect.Parameter.KEYWORD_ONLY
    own = [
        inspect.Parameter(f.name, keyword, default=f.default, annotation=hints[f.name])
        for f in dataclasses.fields(settings)  # type: ignore[arg-type]
    ]
    shared = inspect.signature(_shared_options, eval_str=True).parameters.values()
    parameters = [*own, *shared]

    def command(run_dir: Path | None, as_json: bool, local: bool, **options: Any) -> None:
        chosen = settings(**options)

        def work(folder: Path) -> dict[str, object]:
            run = importlib.import_module(evaluate).run
            return run(chosen, folder, local)  # type: ignore[no-any-return]

        run_humanoid_eval(scenario, chosen.robot, chosen.seed, run_dir, as_json, work, fresh)

    command.__signature__ = inspect.Signature(parameters)  # type: ignore[attr-defined]
    command.__annotations__ = {p.name: p.annotation for p in parameters}
    eval_app.command(scenario, help=help)(command)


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
