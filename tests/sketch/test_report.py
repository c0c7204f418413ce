"""The report's goals table, from the eval summary."""

from __future__ import annotations

from typing import Any

from orchestrator.sketch.report import goal_rows


def _summary(**coordination: Any) -> dict[str, Any]:
    return {
        "svd": {"K": 2, "corr_rotation": 0.995, "corr_translation": 0.975},
        "pursuit": {"success_rate": 1.0, "episodes": 20},
        "coordination": {
            "success_rate": 0.55,
            "collision_rate": 0.4,
            "episodes": 20,
            "collisions_unseen": 0.15,
            **coordination,
        },
        "shuttle_m_s": 0.15,
        "learn_wall_s": 201.2,
    }


def test_each_goal_is_judged_by_its_threshold() -> None:
    rows = goal_rows(_summary())
    assert [ok for _, _, ok in rows] == ["yes", "yes", "**no**", "yes"]
    assert rows[0][1] == "K = 2, 0.995 / 0.975"
    assert "shuttle at 0.15 m/s" in rows[2][0]
    assert rows[2][1] == "0.55 / 0.40 of 20 (collided with under 0.6 s in view: 0.15)"


def test_a_part_left_out_is_not_run_and_a_met_goal_is_met() -> None:
    met = goal_rows(_summary(success_rate=0.95, collision_rate=0.05))
    assert met[2][2] == "yes"
    left_out = goal_rows(_summary(episodes=0))
    assert left_out[2][2] == "not run"
    summary = _summary()
    summary["svd"]["K"] = 3
    assert goal_rows(summary)[0][2] == "**no**"
