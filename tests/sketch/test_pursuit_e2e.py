"""End to end over the real compose graph: stage 1, pursuit learned from easy starts, then a
greedy pursuit from an easy start reaches the target as the referee sees it."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from orchestrator.sketch.experiment import Experimenter, Start
from orchestrator.sketch.phases import pursuit_start
from orchestrator.sketch.run import DEFAULT_COMPOSE, ROBOT, WORLD, graph


@pytest.mark.slow
@pytest.mark.timeout(600)
def test_short_pursuit_reaches_the_target(tmp_path: Path) -> None:
    rng = np.random.default_rng(1)
    with graph(DEFAULT_COMPOSE, tmp_path, seed=1) as node:
        ex = Experimenter(node, WORLD, ROBOT)
        ex.place(Start((-1.0, 0.0), 0.0))
        report = ex.wander(100, 1, lambda _: None)
        assert report.finished and report.metrics["K"] >= 1
        learned = [
            ex.episode("pursue", pursuit_start(rng, 0.0), 10.0, learn=True, epsilon=0.3)
            for _ in range(12)
        ]
        greedy = [ex.episode("pursue", pursuit_start(rng, 0.0), 10.0) for _ in range(3)]
    assert any(e.outcome == "robot_end" or e.touched for e in learned)  # perceived touches
    assert any(e.touched for e in greedy)
