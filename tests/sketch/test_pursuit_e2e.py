"""End to end over the real compose graph: stage 1, then pursuit from easy starts reaches the
target at least once. A learning episode ends when the robot perceives the touch (the target
filling 55 % of its view, a few cm before contact), so the robot's own end of an episode (its
perceived touch) counts as well as the referee's contact."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from orchestrator.sketch.experiment import Experimenter, Start
from orchestrator.sketch.phases import pursuit_start
from orchestrator.sketch.run import ROBOT, WORLD, graph
from orchestrator.zenoh_graph import DEFAULT_COMPOSE


@pytest.mark.slow
@pytest.mark.timeout(600)
def test_short_pursuit_reaches_the_target(tmp_path: Path) -> None:
    rng = np.random.default_rng(1)
    with graph(DEFAULT_COMPOSE, tmp_path, seed=1) as node:
        ex = Experimenter(node, WORLD, ROBOT)
        report = ex.wander(Start((-1.0, 0.0), 0.0), 100, 1, lambda _: None)
        assert report.finished and report.metrics["K"] >= 1
        episodes = [
            ex.episode("pursue", pursuit_start(rng, 0.0), 20.0, learn=True, epsilon=0.3)
            for _ in range(12)
        ]
    assert any(e.touched or e.outcome == "robot_end" for e in episodes)
