"""End to end, in one process: babble a little, learn, approach; one success is enough."""

from __future__ import annotations

import numpy as np
import pytest

from orchestrator.approach.experiment import Rig, approach_trial, learn, random_placement
from orchestrator.approach.graph import WORLD, in_process


@pytest.mark.slow
@pytest.mark.timeout(900)
def test_a_short_babble_is_enough_for_an_approach(tmp_path) -> None:  # type: ignore[no-untyped-def]
    with in_process("hoap1", 0, tmp_path) as graph:
        rig = Rig(graph.orchestrator, WORLD, "hoap1", graph.pump, 120.0)
        samples, _ = learn(rig, 150, seed=0)
        assert samples > 100
        rng = np.random.default_rng(3)
        near = [random_placement(rng, ball_range_m=(0.3, 0.6)) for _ in range(4)]
        trials = [approach_trial(rig, "approach", p) for p in near]
    assert any(t.success for t in trials), [t.ended for t in trials]
    assert all(d.values for t in trials for d in t.decisions if d.chosen)  # eq. 12 logged
