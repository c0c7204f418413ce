"""What the kick evaluation reports: one row per kick, a score per module, one summary per run."""

from __future__ import annotations

import math
import statistics
from typing import Any

from pydantic import BaseModel

from orchestrator.approach.experiment import Point
from orchestrator.kick.experiment import ARRIVAL_M_S, KickTrial
from orchestrator.scenario import Row

VERDICT_FIELDS = frozenset({"miss_m", "speed_m_s", "hit", "verdict"})
"""A row's fields that only a judged kick has (a kick that did not happen has no verdict)."""


class KickRow(Row):
    """One kick as the learner and the referee saw it."""

    module: str
    ended: str
    fell: bool
    error_px: float
    ball_xy_m: Point
    pole_xy_m: Point
    params: dict[str, float] | None
    miss_m: float | None = None
    speed_m_s: float | None = None
    hit: bool | None = None
    verdict: str | None = None

    @classmethod
    def of(cls, module: str, trial: KickTrial) -> KickRow:
        """The trial's and its placement's fields of the same names, and the verdict's."""
        v, params = trial.verdict, None if trial.decision is None else trial.decision.params
        judged: dict[str, Any] = {"verdict": None}
        if v is not None:
            judged = {
                "miss_m": v.miss_m,
                "speed_m_s": v.speed_m_s,
                "hit": v.hit,
                "verdict": v.detail,
            }
        fields = vars(trial) | vars(trial.placement) | {"module": module, "params": params}
        return cls.model_validate(fields | judged)

    def dumped(self) -> dict[str, Any]:
        return self.model_dump(exclude=None if self.hit is not None else set(VERDICT_FIELDS))


class KickScore(BaseModel):
    """Hit rate, median miss and the speeds at the pole of one module's judged kicks."""

    hit_rate: float
    median_error_m: float
    speed_at_pole_m_s: list[float]
    """Slowest, median and fastest speed of the kicks that reached the pole."""
    in_speed_range: int
    """Hits that arrived at a speed a trap can stop."""
    falls: int

    @classmethod
    def of(cls, trials: list[KickTrial]) -> KickScore:
        verdicts = [t.verdict for t in trials if t.verdict is not None]
        misses = [v.miss_m for v in verdicts] or [math.nan]
        speeds = sorted(v.speed_m_s for v in verdicts if v.reached) or [math.nan]
        return cls(
            hit_rate=round(sum(v.hit for v in verdicts) / max(len(trials), 1), 3),
            median_error_m=round(statistics.median(misses), 3),
            speed_at_pole_m_s=[
                round(speeds[0], 3),
                round(statistics.median(speeds), 3),
                round(speeds[-1], 3),
            ],
            in_speed_range=sum(
                ARRIVAL_M_S[0] <= v.speed_m_s <= ARRIVAL_M_S[1] for v in verdicts if v.hit
            ),
            falls=sum(t.fell for t in trials),
        )


class KickRun(BaseModel):
    """The robot and its learning curve: what comes before the learned module's score."""

    robot: str
    learning_curve_px: list[float | None]
    """The learner's own error after each learning kick (None where it saw none)."""


class KickSummary(KickScore, KickRun):
    """The learned module's score with the run around it: the robot and its learning curve
    first (the fields of the last base come first), the baselines and the costs after."""

    baselines: dict[str, KickScore]
    learn_wall_s: float
    restarts: dict[str, int]


def learning_curve_px(learned: list[KickTrial]) -> list[float | None]:
    """The learner's error after each learning kick, to 0.1 px (None where it saw none)."""
    return [None if math.isnan(t.error_px) else round(t.error_px, 1) for t in learned]
