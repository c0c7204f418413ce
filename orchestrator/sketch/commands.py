"""`visuomotor run sketch` and `visuomotor eval sketch` (sub-apps the other scenarios join)."""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path
from typing import Annotated

import typer
from rich.console import Console

from orchestrator.paths import DEFAULT_COMPOSE
from services.runtime.errors import UserError

run_app = typer.Typer(help="Run a scenario end to end and write its report.", no_args_is_help=True)
eval_app = typer.Typer(
    help="Learn a scenario from scratch and print its metrics.", no_args_is_help=True
)

SeedOpt = Annotated[
    int, typer.Option(min=0, help="One seed gives one run (world texture, starts).")
]
EpisodesOpt = Annotated[int, typer.Option(min=1, help="Evaluation episodes per behaviour.")]
ComposeOpt = Annotated[Path, typer.Option("--file", "-f", help="Compose file.")]
ShuttleOpt = Annotated[
    float | None,
    typer.Option(
        "--shuttle-m-s",
        min=0.0,
        help="The shuttle's speed in the evaluation's starts (default: the world's, as learned).",
    ),
]
AttachOpt = Annotated[
    bool,
    typer.Option(
        "--attach",
        help="Drive the sketch graph that already runs (`visuomotor up`, process-compose, other "
        "hosts) through its router ($VM_ZENOH_CONFIG or the loopback one) instead of starting "
        "one; its sim keeps the seed it was started with.",
    ),
]
StoreOpt = Annotated[
    Path,
    typer.Option(help="With --attach: the model store the running services write to."),
]
InProcessOpt = Annotated[
    bool,
    typer.Option(
        "--in-process",
        help="Run the services in this process on the in-memory bus (one seed, one result).",
    ),
]


def _sketch(
    seed: int,
    episodes: int,
    file: Path,
    runs: Path,
    console: Console,
    in_process: bool,
    shuttle_m_s: float | None,
    attach: bool = False,
    store_dir: Path = Path("models"),
) -> dict[str, object]:
    from orchestrator.sketch import report
    from orchestrator.sketch.phases import SHUTTLE_M_S, Budget
    from orchestrator.sketch.run import Attach, execute

    run_dir = runs / f"sketch-{time.strftime('%Y%m%d-%H%M%S')}-s{seed}"
    budget = Budget(
        eval_episodes=episodes, shuttle_m_s=SHUTTLE_M_S if shuttle_m_s is None else shuttle_m_s
    )
    if attach and in_process:
        raise UserError("--attach drives a running graph; --in-process starts its own: pick one")
    running = Attach(store_dir=store_dir) if attach else None
    console.print(f"motion sketch, seed {seed}: everything goes to {run_dir}")
    results = execute(file, run_dir, seed, budget, console, in_process, running)
    console.print("writing the report and its figures")
    summary = report.write(results, run_dir, seed, " ".join(["visuomotor", *sys.argv[1:]]))
    rows = report.goal_rows(summary)
    met = sum(row.met == "yes" for row in rows)
    console.print(
        f"goals met: {met} of {len(rows)}; the report sets each against the five-seed "
        "benchmark, what to expect of one run"
    )
    if not (in_process or attach):
        console.print(f"services' log: {run_dir / 'services.log'}")
    console.print(f"report: {run_dir / 'report.md'} (figures beside it)")
    return summary


@run_app.command("sketch")
def run_sketch(
    seed: SeedOpt = 0,
    episodes: EpisodesOpt = 20,
    file: ComposeOpt = DEFAULT_COMPOSE,
    runs: Annotated[Path, typer.Option(help="Folder of runs.")] = Path("runs"),
    in_process: InProcessOpt = False,
    shuttle_m_s: ShuttleOpt = None,
    attach: AttachOpt = False,
    store_dir: StoreOpt = Path("models"),
) -> None:
    """The motion sketch, stages 1–4 on the mobile robot; writes runs/<id>/report.md."""
    summary = _sketch(
        seed, episodes, file, runs, Console(), in_process, shuttle_m_s, attach, store_dir
    )
    Console().print_json(json.dumps(summary))


@eval_app.command("sketch")
def eval_sketch(
    seed: SeedOpt = 0,
    episodes: EpisodesOpt = 20,
    as_json: Annotated[bool, typer.Option("--json", help="Print one JSON object last.")] = False,
    file: ComposeOpt = DEFAULT_COMPOSE,
    runs: Annotated[Path, typer.Option(help="Folder of runs.")] = Path("runs"),
    in_process: InProcessOpt = False,
    shuttle_m_s: ShuttleOpt = None,
    attach: AttachOpt = False,
    store_dir: StoreOpt = Path("models"),
) -> None:
    """Learn stages 1–3 from scratch, evaluate from unseen random starts, print the metrics."""
    console = Console(stderr=as_json)
    summary = _sketch(
        seed, episodes, file, runs, console, in_process, shuttle_m_s, attach, store_dir
    )
    if as_json:
        print(json.dumps(summary), flush=True)
    else:
        console.print_json(json.dumps(summary))
