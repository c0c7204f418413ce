"""Stage 4's mover guard: the action that keeps clear of a mover's predicted path."""

from __future__ import annotations

import math

import numpy as np

from services.perception.geometry import Rigid
from services.qlearner.movers import (
    GuardConfig,
    action_rates,
    anchor_path,
    clearance,
    guarded,
)

CONFIG = GuardConfig()

FRAME_S = 0.15

#: Robot motions per frame: stand, drive ahead (0.18 m/s), back off, spin left on the spot.
AXLE = np.array([-0.08, 0.0])

SPIN = Rigid(0.2, tuple(AXLE - Rigid(0.2, (0.0, 0.0)).apply(AXLE)))

MOTIONS = [Rigid(0.0, (0.0, 0.0)), Rigid(0.0, (0.027, 0.0)), Rigid(0.0, (-0.027, 0.0)), SPIN]

STAND, AHEAD, BACK, TURN = range(4)

PATHS = [anchor_path(m, FRAME_S, AXLE, CONFIG) for m in MOTIONS]

RATES = action_rates(MOTIONS, FRAME_S, CONFIG)


def test_the_guard_stops_for_a_mover_crossing_ahead_and_not_for_one_leaving() -> None:
    crossing = [(np.array([0.45, 0.35]), np.array([0.0, -0.15]))]  # reaches the path in ~2 s
    assert clearance(PATHS[AHEAD], crossing, CONFIG) < CONFIG.clearance_m
    assert clearance(PATHS[STAND], crossing, CONFIG) >= CONFIG.clearance_m
    assert guarded(AHEAD, PATHS, RATES, crossing, CONFIG) == STAND
    leaving = [(np.array([0.45, -0.2]), np.array([0.0, -0.15]))]
    assert guarded(AHEAD, PATHS, RATES, leaving, CONFIG) == AHEAD
    assert guarded(AHEAD, PATHS, RATES, [], CONFIG) == AHEAD


def test_standing_in_a_movers_way_the_guard_gets_out_of_it() -> None:
    # Coming straight at the robot's side: standing or turning on the spot is hit.
    coming = [(np.array([-0.08, 0.6]), np.array([0.0, -0.15]))]
    choice = guarded(TURN, PATHS, RATES, coming, CONFIG)
    assert choice in (AHEAD, BACK)
    assert clearance(PATHS[choice], coming, CONFIG) >= CONFIG.clearance_m
    assert math.isinf(clearance(PATHS[STAND], [], CONFIG))


def test_the_guard_does_not_dodge_a_mover_into_a_box_standing_still() -> None:
    coming = [(np.array([-0.08, 0.6]), np.array([0.0, -0.15]))]
    box = [(np.array([0.4, 0.0]), np.zeros(2))]
    assert guarded(TURN, PATHS, RATES, coming, CONFIG, box) == BACK
    behind = [(np.array([-0.5, 0.0]), np.zeros(2))]
    assert guarded(TURN, PATHS, RATES, coming, CONFIG, behind) == AHEAD
