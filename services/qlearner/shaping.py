"""This project's extension of the paper's reward: a small reward for perceived progress towards
the thing pursued, so that far from it one action ranks above another."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from services.perception.percepts import Percept


@dataclass(frozen=True)
class Shaping:
    """Our extension of the paper's reward (1 at a touch): ``weight · (Φ(now) − Φ(before))``
    between two consecutive sightings, ``−lost_cost`` when it leaves the view, nothing while
    it stays out of view or when it comes back.

    Why: with γ = 0.9 a touch 40 actions away is worth 0.9⁴⁰ ≈ 0.015, less than the noise of
    the coarse states, so far from the target the sparse reward alone ranks no action above
    another. Φ is minus the apparent distance (``distance_k`` / apparent side, capped) minus how
    far off-centre the thing is: every term is what the camera sees, none is ground truth.
    Losing it costs and finding it earns nothing: a reward for finding it made losing it pay,
    and with neither the robot learned to turn the target out of view and back, since the two
    lost states also stand for the many times it is lost right in front of the target.
    """

    weight: float = 0.5
    distance_k: float = 0.2
    """Apparent side × distance: the target's side is ≈ 0.2 of the width at 1 m."""
    cap: float = 3.0
    centre_weight: float = 0.5
    lost_cost: float = 0.3

    def progress(self, before: Percept | None, now: Percept | None, area: bool = False) -> float:
        """The shaping reward of one step; ``area`` when sizes are area fractions (windows)."""
        if before is None:
            return 0.0
        if now is None:
            return -self.lost_cost
        return self.weight * (potential(now, self, area) - potential(before, self, area))


def potential(percept: Percept, shaping: Shaping, area: bool = False) -> float:
    """Φ of a percept: minus its apparent distance and its offset from the image centre."""
    side = float(np.sqrt(percept.size_frac)) if area else percept.size_frac
    distance = min(shaping.distance_k / max(side, 1e-6), shaping.cap)
    return -distance - shaping.centre_weight * abs(percept.x_frac - 0.5)
