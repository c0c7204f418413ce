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


def test_two_trapped_passes_are_a_round_trip() -> None:
    rally = _rally()
    t = _roll(rally, "hoap1", 0.0, -0.35, 0.40)  # rests 0.06 m from hoap2's toes
    t = _roll(rally, "hoap2", t, 0.40, -0.38)
    assert [p.success for p in rally.passes] == [True, True]
    assert rally.passes[0].receiver == "hoap2" and rally.passes[1].receiver == "hoap1"
    assert rally.round_trips == 1 and rally.summary()["passes"] == 2
    assert rally.round_trip_s == [pytest.approx(6.1)], "first kick to the ball back at rest"
    assert not rally.ended_by


def test_a_ball_stopping_short_breaks_the_run_of_passes() -> None:
    rally = _rally()
    t = _roll(rally, "hoap1", 0.0, -0.35, 0.40)
    t = _roll(rally, "hoap2", t, 0.40, 0.0)  # stops halfway: not trapped
    t = _roll(rally, "hoap1", t, -0.35, 0.40)
    assert [p.success for p in rally.passes] == [True, False, True]
    assert rally.round_trips == 0 and rally.round_trip_s == []
    assert rally.passes[1].rest_from_receiver_m > 0.3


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
    out = swapped_store(tmp_path / "store", tmp_path / "swapped")
    assert (out / "hoap1" / "kick_net" / "v0001.pt").read_text() == "hoap2"
    assert (out / "hoap2" / "kick_net" / "v0001.pt").read_text() == "hoap1"
