"""End to end, in one process: babble a little, learn, then approach from near placements
far more often than the selector's random baseline does from the same placements.

Measured on these seeds: the learned maps reach 7 of 8 placements, random primitives 2 of 8.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from orchestrator.approach.experiment import Rig, approach_trial, learn, random_placement
from orchestrator.approach.graph import WORLD, in_process


@pytest.mark.slow
@pytest.mark.timeout(900)
def test_a_short_babble_is_enough_for_an_approach(tmp_path: Path) -> None:
    """After 150 babbled primitives the maps reach the ball where random primitives do not."""
    with in_process("hoap1", 0, tmp_path) as graph:
        rig = Rig(graph.orchestrator, WORLD, "hoap1", graph.pump, 120.0)
        samples, _ = learn(rig, 150, seed=0)
        assert samples > 100
        rng = np.random.default_rng(3)
        near = [random_placement(rng, ball_range_m=(0.3, 0.6)) for _ in range(8)]
        trials = {
            module: [approach_trial(rig, module, p, index=i) for i, p in enumerate(near)]
            for module in ("approach", "approach_random")
        }
    ours, chance = (sum(t.success for t in trials[m]) for m in ("approach", "approach_random"))
    ended = {m: [t.ended for t in done] for m, done in trials.items()}
    assert ours >= 6, ended
    assert ours - chance >= 3, ended
    assert all(d.values for t in trials["approach"] for d in t.decisions if d.chosen)  # eq. 12
