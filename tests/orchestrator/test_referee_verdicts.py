"""The experimenter's verdicts on kicks and traps, on synthetic ball tracks (no sim)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from orchestrator.kick.experiment import HIT_M, judge_kick, learning_placements
from orchestrator.trap.experiment import (
    ARRIVAL_X_M,
    DECEL_M_S2,
    arrival,
    lateral_m,
    random_roll,
    trapped,
)
from services.models.trap_predictor import ReachCalibration


def _line(start: tuple[float, float], heading_rad: float, length_m: float) -> np.ndarray:
    """A straight track of x, y, speed rows a centimetre apart, slowing from 0.8 m/s."""
    s = np.arange(0.0, length_m, 0.01)
    xy = np.array(start) + s[:, None] * [math.cos(heading_rad), math.sin(heading_rad)]
    speed = np.sqrt(np.maximum(0.64 - 2 * 0.25 * s, 0.0))
    return np.column_stack([xy, speed])


def test_a_ball_rolled_at_the_pole_hits_it_and_one_aside_misses_by_its_offset() -> None:
    pole = (1.0, 0.0)
    hit = judge_kick(_line((0.1, 0.0), 0.0, 0.95), pole)
    assert hit.hit and hit.miss_m < 1e-6
    assert hit.speed_m_s == pytest.approx(math.sqrt(0.64 - 0.5 * 0.75), abs=0.02), "at 0.15 m"
    aside = judge_kick(_line((0.1, 0.2), 0.0, 1.5), pole)
    assert not aside.hit and aside.miss_m == pytest.approx(0.2, abs=0.01)


def test_a_ball_stopped_short_or_not_kicked_misses() -> None:
    short = judge_kick(_line((0.1, 0.0), 0.0, 0.5), (1.0, 0.0))
    assert not short.reached and not short.hit and short.speed_m_s == 0.0
    still = judge_kick(np.tile([0.1, 0.0, 0.0], (20, 1)), (1.0, 0.0))
    assert not still.reached and "did not move" in still.detail


def test_a_ball_bent_by_the_pole_is_judged_by_where_it_was_heading() -> None:
    """Up to contact the path heads 0.05 m beside the pole's centre; then it bounces back."""
    heading = math.atan2(0.05, 0.9)
    track = _line((0.1, 0.0), heading, 0.85)
    bounce = track[-1] + np.array([[-0.01 * k, 0.0, 0.2] for k in range(1, 20)])
    verdict = judge_kick(np.vstack([track, bounce]), (1.0, 0.0))
    assert verdict.hit and verdict.miss_m == pytest.approx(0.05, abs=0.01) and HIT_M > 0.05


def test_learning_placements_show_every_kind_of_kick_in_each_block_of_six() -> None:
    placements = learning_placements(np.random.default_rng(0), 12)
    for block in (placements[:6], placements[6:]):
        kinds = {(p.ball_xy_m[1] > 0, int((p.pole_xy_m[1] + 0.4) // (0.8 / 3))) for p in block}
        assert len(kinds) == 6


def test_a_roll_arrives_at_the_feet_line_at_the_speed_asked_for() -> None:
    rng = np.random.default_rng(1)
    for reachable in (True, False):
        roll = random_roll(rng, 0.05, reachable)
        distance = math.hypot(roll.start_xy_m[0] - ARRIVAL_X_M, roll.start_xy_m[1] - roll.aim_y_m)
        arriving = math.sqrt(roll.speed_m_s**2 - 2 * DECEL_M_S2 * distance)
        assert 0.3 <= arriving <= 1.0
        assert (abs(roll.aim_y_m) <= 0.095) == reachable


def test_arrival_and_the_trap_verdict_read_the_track() -> None:
    t = np.arange(0.0, 4.0, 0.05)
    x = np.maximum(1.0 - 0.5 * t, 0.08)  # reaches the line at 1.74 s, rests against the toes
    speed = np.where(x > 0.08, 0.5, 0.0)
    soles = np.tile([0.01, 0.04, 0.0, 0.01, -0.04, 0.0], (len(t), 1))
    track = np.column_stack([t, x, np.full_like(t, 0.04), speed, soles])
    when, aside = arrival(track)  # type: ignore[misc]
    assert when == pytest.approx((1.0 - ARRIVAL_X_M) / 0.5, abs=1e-6) and aside == 0.04
    ok, verdict = trapped(track, when, (0.1, 0.06))
    assert ok and verdict.startswith("0.02 m"), "0.08 ahead of a sole centre, 0.05 of its toe"
    rolled_on = track.copy()
    rolled_on[:, 3] = 0.5
    assert not trapped(rolled_on, when, (0.1, 0.06))[0]


def test_the_reach_calibration_turns_an_image_u_into_a_place_beside_the_body() -> None:
    reach = ReachCalibration(70.0, -200.0, 90.0, 200.0, 0.05, 8.0)
    assert lateral_m(reach, 70.0) == pytest.approx(0.045)
    assert lateral_m(reach, 60.0) == pytest.approx(0.095)
    assert lateral_m(reach, 100.0) == pytest.approx(-0.095)
