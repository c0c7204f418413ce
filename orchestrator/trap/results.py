"""What the trap evaluation reports: one row per roll, a score per module, one summary per run."""

from __future__ import annotations

import statistics

import numpy as np
from pydantic import BaseModel

from orchestrator.approach.experiment import Point
from orchestrator.scenario import Row
from orchestrator.trap.experiment import TrapTrial


class TrapRow(Row):
    """One roll as the referee judged it, with the traps the selector chose."""

    module: str
    ended: str
    success: bool
    fell: bool
    verdict: str
    reachable: bool
    start_xy_m: Point
    speed_m_s: float
    aim_y_m: float
    dt_error_s: float | None
    dx_error_m: float | None
    chosen: list[tuple[str, dict[str, float]]]
    """Each primitive the selector chose, with its parameters."""

    @classmethod
    def of(cls, module: str, trial: TrapTrial) -> TrapRow:
        """The trial's and its roll's fields of the same names, and the traps chosen."""
        chosen = [(d.chosen, d.params) for d in trial.decisions if d.chosen]
        return cls.model_validate(
            vars(trial) | vars(trial.roll) | {"module": module, "chosen": chosen}
        )


class Spread(BaseModel):
    """The median and 90th percentile of a set of errors (None when there are none)."""

    median: float | None
    p90: float | None

    @classmethod
    def of(cls, values: list[float]) -> Spread:
        if not values:
            return cls(median=None, p90=None)
        return cls(
            median=round(statistics.median(values), 3),
            p90=round(float(np.percentile(values, 90)), 3),
        )


class TrapScore(BaseModel):
    """Success over the reachable rolls, unreachable ones recognised, errors at 0.6 s."""

    success_rate: float
    rolls: int
    unreachable_recognised: int
    unreachable_rolls: int
    falls: int
    dt_error_s: Spread
    dx_error_m: Spread

    @classmethod
    def of(cls, trials: list[TrapTrial]) -> TrapScore:
        reachable = [t for t in trials if t.roll.reachable]
        others = [t for t in trials if not t.roll.reachable]
        return cls(
            success_rate=round(sum(t.success for t in reachable) / max(len(reachable), 1), 3),
            rolls=len(reachable),
            unreachable_recognised=sum(t.ended == "unreachable" for t in others),
            unreachable_rolls=len(others),
            falls=sum(t.fell for t in trials),
            dt_error_s=Spread.of([t.dt_error_s for t in reachable if t.dt_error_s is not None]),
            dx_error_m=Spread.of([t.dx_error_m for t in reachable if t.dx_error_m is not None]),
        )


class TrapRun(BaseModel):
    """The robot: what comes before the learned module's score."""

    robot: str


class TrapSummary(TrapScore, TrapRun):
    """The learned module's score with the run around it: the robot first (the fields of the
    last base come first), the baselines, the predictor's training and the costs after."""

    baselines: dict[str, TrapScore]
    predictor: dict[str, float]
    """The predictor's training metrics, to three places."""
    learn_wall_s: float
    camera: str
    restarts: dict[str, int]
