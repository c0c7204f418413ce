"""What the approach evaluation reports: one row per trial, one summary per run."""

from __future__ import annotations

import statistics
from typing import Any

from pydantic import BaseModel

from orchestrator.approach.experiment import Trial
from orchestrator.scenario import Row


class ApproachRow(Row):
    """One approach as the referee judged it, with the selector's trace."""

    controller: str
    success: bool
    primitives: int
    fell: bool
    ended: str
    verdict: str
    ball_xy_m: tuple[float, float]
    partner_xy_m: tuple[float, float]
    trace: list[dict[str, Any]]

    @classmethod
    def of(cls, controller: str, trial: Trial) -> ApproachRow:
        """The trial's and its placement's fields of the same names."""
        return cls.model_validate(vars(trial) | vars(trial.placement) | {"controller": controller})


def success_rate(trials: list[Trial]) -> float:
    """The share of trials that ended in position, to three places."""
    return round(sum(t.success for t in trials) / max(len(trials), 1), 3)


class ApproachSummary(BaseModel):
    """The learned controller's approaches, the learning behind them and the baselines' rates."""

    robot: str
    success_rate: float
    primitives_median: int | float
    """Primitives of the successful approaches (0 when none succeeded)."""
    falls: int
    samples_used: int
    learn_wall_s: float
    restarts: dict[str, int]
    baselines: dict[str, float]
    """Each baseline controller's success rate on the same placements."""

    @classmethod
    def of(
        cls,
        robot: str,
        results: dict[str, list[Trial]],
        ours: str,
        samples: int,
        learn_wall_s: float,
        restarts: dict[str, int],
    ) -> ApproachSummary:
        """The summary of every controller's trials, ``ours`` the learned one."""
        mine = results[ours]
        return cls(
            robot=robot,
            success_rate=success_rate(mine),
            primitives_median=statistics.median([t.primitives for t in mine if t.success] or [0]),
            falls=sum(t.fell for t in mine),
            samples_used=samples,
            learn_wall_s=round(learn_wall_s, 1),
            restarts=restarts,
            baselines={name: success_rate(done) for name, done in results.items() if name != ours},
        )
