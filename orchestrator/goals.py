"""The goals a sketch run is judged by: per name, a threshold, how a measurement must compare
with it, what of the papers it reproduces, and what the five-seed benchmark measured for it.
The report reads them, so a goal and its reference are set once."""

from __future__ import annotations

import operator
from collections.abc import Callable
from dataclasses import dataclass
from typing import Literal

Comparison = Literal["==", ">", ">=", "<", "<="]
_COMPARE: dict[Comparison, Callable[[float, float], bool]] = {
    "==": operator.eq,
    ">": operator.gt,
    ">=": operator.ge,
    "<": operator.lt,
    "<=": operator.le,
}
_SYMBOL: dict[Comparison, str] = {"==": "=", ">": ">", ">=": "≥", "<": "<", "<=": "≤"}

FIVE_SEEDS_COMMAND = (
    "benchmarks/sketch_seeds.py --seeds 0,1,2,3,4 --only pursuit,coordination --out runs/seeds-s15b"
)
"""The benchmark behind every :class:`FiveSeeds` figure: seeds 0–4 learned from scratch in
process, 20 evaluation episodes each on their own unseen starts (README, "Goals and results")."""
FIVE_SEEDS_EPISODES = 20
"""Evaluation episodes per seed in :data:`FIVE_SEEDS_COMMAND`."""
RESULTS_DOC = "docs/motion-sketch.md"
"""Where the design's limits on the goals it misses are analysed (its section below)."""
RESULTS_SECTION = "Results and what limits them"


@dataclass(frozen=True)
class FiveSeeds:
    """What :data:`FIVE_SEEDS_COMMAND` measured for a goal's quantity: the range over the five
    seeds and their mean (None where the README gives no mean)."""

    low: float
    high: float
    mean: float | None = None
    digits: str = ".2f"

    def __str__(self) -> str:
        if self.low == self.high:
            return f"{self.low:{self.digits}} on every seed"
        span = f"{self.low:{self.digits}}–{self.high:{self.digits}}"
        if self.mean is None:
            return f"range {span}"
        return f"mean {self.mean:{self.digits}} (range {span})"


@dataclass(frozen=True)
class Goal:
    """A measurement's goal: ``measured <comparison> threshold``."""

    threshold: float
    comparison: Comparison
    reproduces: str
    """The paper's figure or section the measurement reproduces ("" for a goal of its own)."""
    digits: str = "g"
    """How the report writes the threshold (a format spec)."""
    five_seeds: FiveSeeds | None = None
    """The benchmark's figure for this quantity; None where it was not measured."""
    note: str = ""
    """What the report says beside the five-seed figure (or what was measured in its place)."""

    def met(self, measured: float) -> bool:
        """True when ``measured`` meets the goal."""
        return _COMPARE[self.comparison](measured, self.threshold)

    @property
    def higher_is_better(self) -> bool:
        """Whether a larger measurement is closer to the goal (False for a ceiling)."""
        return self.comparison in (">", ">=", "==")

    def __str__(self) -> str:
        return f"{_SYMBOL[self.comparison]} {self.threshold:{self.digits}}"


SKETCH_GOALS: dict[str, Goal] = {
    "basis_k": Goal(
        2, "==", "the motion-sketch paper Figs. 2–4", five_seeds=FiveSeeds(2, 2, digits="g")
    ),
    "basis_corr": Goal(
        0.9,
        ">",
        "the motion-sketch paper Figs. 2–4",
        five_seeds=FiveSeeds(0.956, 0.984, digits=".3f"),
        note="the lower of the two, translation on every seed; rotation 0.996–0.997",
    ),
    "pursuit_success": Goal(
        0.95, ">=", "the motion-sketch paper §4", five_seeds=FiveSeeds(0.95, 1.0, 0.98)
    ),
    "coordination_success": Goal(
        0.9, ">=", "the motion-sketch paper §4", digits=".2f", five_seeds=FiveSeeds(0.1, 0.8, 0.59)
    ),
    "coordination_collisions": Goal(
        0.05, "<=", "the motion-sketch paper §4", five_seeds=FiveSeeds(0.1, 0.3, 0.2)
    ),
    "learn_wall_s": Goal(
        600.0,
        "<",
        "",
        note="the five seeds learned stages 1–2 only, in 154–187 s two runs at once; "
        "a seed-0 zenoh run learned stages 1–3 in 209 s",
    ),
}
