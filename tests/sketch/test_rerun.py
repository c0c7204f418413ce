"""Rerunning an evaluation on stored models: the parts asked for, and a run without models."""

from __future__ import annotations

from pathlib import Path

import pytest

from orchestrator.sketch.phases import EVALUATIONS, evaluation_parts
from orchestrator.sketch.run import evaluate_stored


def test_evaluation_parts_are_checked_against_the_evaluation() -> None:
    assert evaluation_parts("pursuit,coordination") == ("pursuit", "coordination")
    assert evaluation_parts(",".join(EVALUATIONS)) == EVALUATIONS
    with pytest.raises(ValueError, match="unknown parts \\['pursuits'\\]"):
        evaluation_parts("pursuits,coordination")


def test_a_run_without_a_motion_basis_is_refused_before_anything_starts(tmp_path: Path) -> None:
    (tmp_path / "models").mkdir()
    with pytest.raises(FileNotFoundError, match="motion_basis"):
        evaluate_stored(tmp_path, seed=0, episodes=1, only=("pursuit",))
