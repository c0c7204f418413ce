"""The rally referee on scripted ball tracks: passes, round trips, failed passes, the ends."""

from __future__ import annotations

import pytest

from orchestrator.rally.referee import IDLE_S, Rally
from schemas.referee import BodyPose

SOLE = (0.08, 0.05)


def _rally() -> Rally:
    return Rally(("hoap1", "hoap2"), (4.0, 3.0), {"hoap1": SOLE, "hoap2": SOLE})


def _poses(ball: tuple[float, float]) -> dict[str, BodyPose]:
    """hoap1's soles at x = -0.5, hoap2's at x = +0.5 (facing it), the ball."""
    poses = {"ball": BodyPose(name="ball", x_m=ball[0], y_m=ball[1], z_m=0.04, yaw_rad=0.0)}
    for robot, x, yaw in (("hoap1", -0.5, 0.0), ("hoap2", 0.5, 3.14159)):
        for side, y in (("left", 0.04), ("right", -0.04)):
            name = f"{robot}/{side}_foot"
            poses[name] = BodyPose(name=name, x_m=x, y_m=y, z_m=0.0, yaw_rad=yaw)
    return poses


def _roll(rally: Rally, kicker: str, t0: float, start: float, end: float) -> float:
    """A kick at ``t0`` rolling the ball from x = start to x = end in 2 s, then at rest."""
    rally.on_kick(kicker, t0)
    for k in range(41):
        x = start + (end - start) * min(k / 20, 1.0)
        rally.on_state(t0 + 0.1 * k, _poses((x, 0.0)), 0.5 if k < 20 else 0.0)
    return t0 + 4.1


def test_the_next_kick_by_the_receiver_makes_a_pass_and_two_a_round_trip() -> None:
    rally = _rally()
    rally.on_state(0.0, _poses((-0.35, 0.0)), 0.0)  # the ball at hoap1's feet before the kick
    t = _roll(rally, "hoap1", 0.0, -0.35, 0.40)  # rests 0.06 m from hoap2's toes
    t = _roll(rally, "hoap2", t, 0.40, -0.38)
    assert rally.passes[0].success and rally.passes[0].clean, "hoap2 kicked next"
    assert not rally.passes[1].resolved_s, "open until the next kick"
    _roll(rally, "hoap1", t, -0.38, 0.40)
    assert [p.success for p in rally.passes] == [True, True, False]
    assert rally.round_trips == 1 and rally.summary()["passes"] == 2
    assert rally.round_trip_s == [pytest.approx(8.2)], "first kick to the kick it came back to"
    first = rally.passes[0]
    assert first.heading_error_rad == pytest.approx(0.0, abs=1e-6), "straight at the feet"
    assert first.arrival_m_s == 0.5 and first.lateral_m == pytest.approx(0.0, abs=1e-4)
    assert not rally.ended_by


def test_a_ball_stopping_short_is_a_pass_that_is_not_clean() -> None:
    rally = _rally()
    t = _roll(rally, "hoap1", 0.0, -0.35, 0.0)  # stops halfway; hoap2 walks to it and kicks
    _roll(rally, "hoap2", t + 5.0, 0.0, -0.38)
    first = rally.passes[0]
    assert first.success and not first.clean and first.rest_from_receiver_m > 0.3
    assert first.lateral_m == pytest.approx(0.0, abs=1e-4), "lay short of the feet line, on it"
    assert rally.summary()["clean_passes"] == 0 and rally.summary()["pass_rate"] == 1.0


def test_a_pass_fails_when_the_kicker_kicks_again_touches_it_or_nobody_kicks_in_time() -> None:
    again = _rally()
    t = _roll(again, "hoap1", 0.0, -0.35, 0.0)
    _roll(again, "hoap1", t, -0.35, 0.40)
    assert again.passes[0].why == "the kicker kicked again"
    touched = _rally()
    t = _roll(touched, "hoap1", 0.0, -0.35, 0.0)
    touched.on_touch("hoap1", t)
    _roll(touched, "hoap2", t + 1.0, 0.0, -0.38)
    assert touched.passes[0].why == "the kicker touched it again"
    late = _rally()
    _roll(late, "hoap1", 0.0, -0.35, 0.0)
    late.on_state(31.0, _poses((0.0, 0.0)), 0.0)
    assert not late.passes[0].success and "in 30 s" in late.passes[0].why
    assert late.summary()["pass_rate"] == 0.0 and late.round_trips == 0


def test_both_robots_going_for_the_ball_at_once_is_counted() -> None:
    rally = _rally()
    rally.on_going("hoap1", True)
    rally.on_going("hoap2", False)
    rally.on_going("hoap2", True)
    rally.on_going("hoap1", True)  # still both: the same time
    rally.on_going("hoap1", False)
    rally.on_going("hoap1", True)
    assert rally.both_went == 2


def test_the_rally_ends_off_the_field_on_a_fall_or_with_no_touch() -> None:
    off = _rally()
    off.on_state(1.0, _poses((2.5, 0.0)), 0.3)
    assert off.ended_by == "the ball left the field"
    fell = _rally()
    fell.on_fall("hoap2")
    assert fell.ended_by == "hoap2 fell" and fell.falls == 1
    idle = _rally()
    idle.on_state(IDLE_S + 1.0, _poses((0.0, 0.0)), 0.0)
    assert "no touch" in idle.ended_by


def test_the_swapped_store_gives_each_robot_the_others_models(tmp_path) -> None:  # type: ignore[no-untyped-def]
    from orchestrator.rally.evaluate import swapped_store

    for robot in ("hoap1", "hoap2"):
        (tmp_path / "store" / robot / "kick_net").mkdir(parents=True)
        (tmp_path / "store" / robot / "kick_net" / "v0001.pt").write_text(robot)
    out = swapped_store(tmp_path / "store", tmp_path / "swapped", ("hoap1", "hoap2"))
    assert (out / "hoap1" / "kick_net" / "v0001.pt").read_text() == "hoap2"
    assert (out / "hoap2" / "kick_net" / "v0001.pt").read_text() == "hoap1"


def test_a_slow_kick_rests_where_it_stopped_not_where_it_lay_before_the_strike() -> None:
    """The ball lies still for 1.2 s after the kick starts (a slow swing meets it late) and the
    kicker's foot touches it then: the kick itself; its rest is where it stopped, at hoap2."""
    rally = _rally()
    rally.on_kick("hoap1", 0.0)
    for k in range(13):
        rally.on_state(0.1 * k, _poses((-0.35, 0.0)), 0.0)
    rally.on_touch("hoap1", 1.6)
    for k in range(21):
        rally.on_state(
            1.3 + 0.1 * k, _poses((-0.35 + 0.75 * min(k / 15, 1.0), 0.0)), 0.3 if k < 15 else 0.0
        )
    _roll(rally, "hoap2", 4.0, 0.40, -0.38)
    first = rally.passes[0]
    assert first.success and first.clean and first.rest_from_receiver_m < 0.1
