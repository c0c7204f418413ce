"""The goals a sketch run is judged by: per name, a threshold, how a measurement must compare
with it, and what of the papers it reproduces. The report reads them, so a goal is set once."""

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


@dataclass(frozen=True)
class Goal:
    """A measurement's goal: ``measured <comparison> threshold``."""

    threshold: float
    comparison: Comparison
    reproduces: str
    """The paper's figure or section the measurement reproduces ("" for a goal of its own)."""
    digits: str = "g"
    """How the report writes the threshold (a format spec)."""

    def met(self, measured: float) -> bool:
        """True when ``measured`` meets the goal."""
        return _COMPARE[self.comparison](measured, self.threshold)

    def __str__(self) -> str:
        return f"{_SYMBOL[self.comparison]} {self.threshold:{self.digits}}"


SKETCH_GOALS: dict[str, Goal] = {
    "basis_k": Goal(2, "==", "the motion-sketch paper Figs. 2–4"),
    "basis_corr": Goal(0.9, ">", "the motion-sketch paper Figs. 2–4"),
    "pursuit_success": Goal(0.95, ">=", "the motion-sketch paper §4"),
    "coordination_success": Goal(0.9, ">=", "the motion-sketch paper §4", digits=".2f"),
    "coordination_collisions": Goal(0.05, "<=", "the motion-sketch paper §4"),
    "learn_wall_s": Goal(600.0, "<", ""),
}
