"""End to end over the real compose graph: stage 1, then pursuit learned from starts 0.27 to
0.6 m from the target reaches it far more often than random actions from the same starts.

A learning episode ends when the robot perceives the touch (the target filling 55 % of its
view, a few cm before contact), so that end counts as well as the referee's contact. The
baseline, ε = 1, takes uniformly random actions as the ``random`` task does but ends at the
same perceived touch (the ``random`` task never ends itself). The easiest starts (0.27 m,
facing the target) cannot tell learning from chance: any first action is a perceived touch
there, and random actions reached 8 of 12 of them.

Measured on these seeds: learning reaches 12 of 12, random actions 1 of 6 (1 of all 12).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from orchestrator.paths import DEFAULT_COMPOSE
from orchestrator.sketch.experiment import Episode, Experimenter, Start
from orchestrator.sketch.phases import pursuit_start
from orchestrator.sketch.run import ROBOT, WORLD, graph


def _reached(episode: Episode) -> bool:
    """The referee saw the touch, or the robot ended the episode at its perceived touch."""
    return episode.touched or episode.outcome == "robot_end"


@pytest.mark.slow
@pytest.mark.timeout(600)
def test_short_pursuit_reaches_the_target(tmp_path: Path) -> None:
    """Twelve learning episodes reach the target mostly; random actions from their starts do not."""
    rng = np.random.default_rng(1)
    starts = [pursuit_start(rng, 0.15) for _ in range(12)]
    with graph(DEFAULT_COMPOSE, tmp_path, seed=1) as node:
        ex = Experimenter(node, WORLD, ROBOT)
        report = ex.wander(Start((-1.0, 0.0), 0.0), 100, 1, lambda _: None)
        assert report.finished and report.metrics["K"] >= 1
        learned = [ex.episode("pursue", s, 20.0, learn=True, epsilon=0.3) for s in starts]
        chance = [ex.episode("pursue", s, 20.0, learn=True, epsilon=1.0) for s in starts[:6]]
    outcomes = [e.outcome for e in learned + chance]
    learned_rate = sum(map(_reached, learned)) / len(learned)
    chance_rate = sum(map(_reached, chance)) / len(chance)
    assert learned_rate >= 0.75, outcomes
    assert learned_rate - chance_rate >= 0.5, outcomes
