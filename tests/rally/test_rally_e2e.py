"""End to end over zenoh: both robots learn small models, then their two brains play on one
sim. With models this small a pass is not certain; what must hold is the hand-over: the first
kicker approaches and kicks at its partner, and the partner, receiving, puts out a trap and
then goes for the ball."""

from __future__ import annotations

from pathlib import Path

import pytest

from orchestrator.rally.experiment import rally_on_graph
from orchestrator.rally.learn import learn_humanoid

pytestmark = [pytest.mark.slow, pytest.mark.timeout(1800)]


def test_the_first_kick_is_received_and_answered(tmp_path: Path) -> None:
    store = tmp_path / "models"
    for robot in ("hoap1", "hoap2"):
        learn_humanoid(robot, 1, store, tmp_path / robot, babble=150, kicks=6, rolls=8)
    play = rally_on_graph(1, store, tmp_path / "rally", round_trips=1, max_sim_s=40.0)
    assert play.rally.passes and play.rally.passes[0].kicker == "hoap1", play.rally.ended_by
    trapped = [d for d in play.decisions if d.robot == "hoap2" and d.reason == "trap"]
    assert trapped, "the receiver put out a trap"
    went = [s for s in play.timeline if s.robot == "hoap2" and s.module == "approach"]
    assert went and went[0].stamp_s > trapped[0].stamp_s, "then went for the ball"
    assert play.rally.falls == 0
