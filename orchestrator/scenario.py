"""The scenario pattern of the humanoid experiments (approach, kick, trap), after dm_control's
composer ``Task``: the framework owns the trial loop and the comparison; a scenario supplies an
episode's hooks (initialise, before the request, should terminate, judge) and its rows."""

from __future__ import annotations

import json
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from functools import partial
from pathlib import Path
from typing import TYPE_CHECKING, Any, Protocol, TypeVar

from pydantic import BaseModel
from rich.progress import Progress

from schemas.learning import SelectorDecision

if TYPE_CHECKING:
    from orchestrator.approach.experiment import Rig

Case = TypeVar("Case")
"""What one trial is run on: a placement, a roll."""
Result = TypeVar("Result")
Result_co = TypeVar("Result_co", covariant=True)


@dataclass(frozen=True)
class Start:
    """Where the rig's logs stood when a trial's world was placed."""

    falls: int
    decisions: int

    def end(self, rig: Rig) -> SelectorDecision | None:
        """The selector's first decision since the start that ends the module (an outcome)."""
        return next((d for d in rig.decisions[self.decisions :] if d.outcome is not None), None)


class Episode(Protocol[Result_co]):
    """One trial's hooks, from the placement to the verdict; :func:`run_trial` calls them."""

    what: str
    """What the gate waits on while the module runs (its timeout message)."""

    def initialise(self, rig: Rig) -> None:
        """Place the world for the trial."""

    def before_request(self, rig: Rig) -> None:
        """After the start is marked, before the module is requested."""

    def should_terminate(self, rig: Rig, start: Start) -> bool:
        """Asked at every decision point of the gate: whether the trial is over."""

    def judge(self, rig: Rig, start: Start) -> Result_co:
        """The trial's result, once it is over."""


def run_trial(
    rig: Rig, label: str, module: str, index: int, episode: Callable[[], Episode[Result]]
) -> Result:
    """Trial ``index`` of ``module`` with a fresh ``episode``'s hooks: place, request, judge at
    the gate until over, stop the module (run again from the placement if a restart cuts it)."""

    def attempt() -> Result:
        hooks = episode()
        hooks.initialise(rig)
        start = Start(rig.falls, len(rig.decisions))
        hooks.before_request(rig)
        ask = lambda: rig.request(module, index)  # noqa: E731
        ask()
        ended = lambda: start.end(rig) is not None  # noqa: E731
        over = partial(hooks.should_terminate, rig, start)
        rig.gate.run(rig.pump, over, ended, rig.timeout_s, hooks.what, ask)
        result = hooks.judge(rig, start)
        rig.request("stop")
        return result

    return rig.restarts.run(label, attempt)


def each(
    label: str,
    cases: Sequence[Case],
    trial: Callable[[Case, int], Result],
    progress: Progress,
    first_index: int = 0,
) -> list[Result]:
    """``trial`` on every case in order (trial indices from ``first_index``), on a progress bar."""
    task = progress.add_task(label, total=len(cases))
    results = []
    for i, case in enumerate(cases):
        results.append(trial(case, first_index + i))
        progress.advance(task)
    return results


def compare(
    robot: str,
    controllers: Mapping[str, str],
    cases: Sequence[Case],
    trial: Callable[[str, Case, int], Result],
    progress: Progress,
    first_index: int = 0,
) -> dict[str, list[Result]]:
    """Every controller (name → selector module) on the same cases, one after the other."""
    return {
        name: each(f"{robot} {name}", cases, partial(trial, module), progress, first_index)
        for name, module in controllers.items()
    }


class Row(BaseModel):
    """One trial's line in a run folder's JSON-lines log."""

    def dumped(self) -> dict[str, Any]:
        """The line's fields, in their declared order."""
        return self.model_dump()


def write_rows(path: Path, rows: Sequence[Row]) -> None:
    """One JSON object a line, as ``json.dumps`` writes it."""
    with path.open("w") as handle:
        for row in rows:
            handle.write(json.dumps(row.dumped()) + "\n")
