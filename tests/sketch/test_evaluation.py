"""The evaluation: the same starts whatever the shuttle's speed, and what each collision hit."""

from __future__ import annotations

from orchestrator.sketch.experiment import Episode, Start
from orchestrator.sketch.phases import SHUTTLE_M_S, Budget, evaluate, evaluation_summary


class _Recorder:
    """Stands in for the experimenter: records each episode's task and start."""

    def __init__(self) -> None:
        self.starts: list[tuple[str, Start]] = []

    def episode(self, task: str, start: Start, max_s: float, **_: object) -> Episode:
        self.starts.append((task, start))
        return Episode(task, "timeout", max_s, 0, False, False, [], dict(start.obstacles))


def _starts(shuttle_m_s: float) -> list[tuple[str, Start]]:
    recorder = _Recorder()
    budget = Budget(eval_episodes=4, shuttle_m_s=shuttle_m_s)
    only = ("avoidance", "coordination")
    evaluate(recorder, 3, budget, lambda name, total: lambda n: None, only)  # type: ignore[arg-type]
    return recorder.starts


def test_a_slower_shuttle_crosses_the_same_starts() -> None:
    usual, slow = _starts(SHUTTLE_M_S), _starts(0.05)
    assert [task for task, _ in usual] == ["avoid"] * 4 + ["coordinate"] * 4
    assert len(usual) == len(slow)
    movers = 0
    for (_, a), (_, b) in zip(usual, slow, strict=True):
        assert (a.robot_xy_m, a.robot_yaw_rad) == (b.robot_xy_m, b.robot_yaw_rad)
        assert a.obstacles.keys() == b.obstacles.keys()
        if "shuttle" in a.obstacles:
            movers += 1
            (*where_a, speed_a, heading_a), (*where_b, speed_b, heading_b) = (
                a.obstacles["shuttle"],
                b.obstacles["shuttle"],
            )
            assert (where_a, heading_a) == (where_b, heading_b)
            assert (speed_a, speed_b) == (SHUTTLE_M_S, 0.05)
        if "box" in a.obstacles:
            assert a.obstacles["box"] == b.obstacles["box"]
    assert movers == 2 + 4  # every other avoidance start, every coordination start


def _coordination(touched: bool, *hits: str) -> Episode:
    return Episode("coordinate", "timeout", 60.0, 100, bool(hits), touched, [], {}, {}, [*hits])


def test_collisions_are_told_apart_by_what_was_hit() -> None:
    episodes = [
        _coordination(True),
        _coordination(True, "shuttle"),
        _coordination(False, "box", "shuttle"),
        _coordination(True, "box"),
    ]
    rates = evaluation_summary({"coordination": episodes})["coordination"]
    assert isinstance(rates, dict)
    assert (rates["success_rate"], rates["collision_rate"], rates["touched"]) == (0.25, 0.75, 0.75)
    assert rates["collisions_with"] == {"box": 0.5, "shuttle": 0.5}


def test_collisions_from_outside_the_view_are_counted() -> None:
    seen, unseen = _coordination(True, "shuttle"), _coordination(True, "shuttle")
    seen.collision_warning_s, unseen.collision_warning_s = 3.0, 0.3
    assert not seen.unseen_collision and unseen.unseen_collision
    rates = evaluation_summary({"coordination": [seen, unseen, _coordination(True)]})
    coordination = rates["coordination"]
    assert isinstance(coordination, dict)
    assert coordination["collisions_unseen"] == 0.333
