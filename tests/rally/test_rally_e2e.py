"""End to end over zenoh: both robots learn small models, then their two brains play on one
sim, on one host and split over three (the sim on one, each brain on its own, three routers).
With models this small a pass is not certain; what must hold is the hand-over: the first
kicker approaches and kicks at its partner, and the partner, receiving, puts out a trap and
then goes for the ball."""

from __future__ import annotations

import os
from contextlib import ExitStack
from pathlib import Path

import pytest

from orchestrator.rally.experiment import PROCESSES, ROBOTS, WORLD, Play, play, rally_on_graph
from orchestrator.rally.experiment import variables as rally_variables
from orchestrator.rally.learn import learn_humanoid
from orchestrator.zenoh_graph import attached, free_port
from tests.processes import hosts_file, visuomotor_up

pytestmark = [pytest.mark.slow, pytest.mark.timeout(1800)]
SPLIT = {
    "sim": ["sim-pass"],
    **{
        robot: [f"{s}-{robot}" for s in ("vision", "learner", "selector", "behavior")]
        for robot in ROBOTS
    },
}


@pytest.fixture(scope="module")
def store(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """Both robots' small models."""
    tmp = tmp_path_factory.mktemp("learned")
    for robot in ROBOTS:
        learn_humanoid(robot, 1, tmp / "models", tmp / robot, babble=150, kicks=6, rolls=8)
    return tmp / "models"


def _handed_over(found: Play) -> None:
    assert found.rally.passes and found.rally.passes[0].kicker == "hoap1", found.rally.ended_by
    trapped = [d for d in found.decisions if d.robot == "hoap2" and d.reason == "trap"]
    assert trapped, "the receiver put out a trap"
    went = [s for s in found.timeline if s.robot == "hoap2" and s.module == "approach"]
    assert went and went[0].stamp_s > trapped[0].stamp_s, "then went for the ball"
    assert found.rally.falls == 0


def test_the_first_kick_is_received_and_answered(store: Path, tmp_path: Path) -> None:
    _handed_over(rally_on_graph(1, store, tmp_path / "rally", round_trips=1, max_sim_s=40.0))


def test_the_same_hand_over_with_each_brain_on_its_own_host(
    store: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    routers = {name: f"tcp/127.0.0.1:{free_port()}" for name in SPLIT}
    path = hosts_file(tmp_path, SPLIT, routers)
    env = dict(os.environ, **rally_variables(1, store))
    monkeypatch.setenv("VM_ZENOH_ENDPOINT", routers["sim"])
    with ExitStack() as stack:
        for name in SPLIT:
            args = ["--hosts", str(path), "--host", name]
            stack.enter_context(visuomotor_up(args, env, tmp_path / f"{name}.log"))
        with attached(WORLD, ROBOTS[0], list(PROCESSES)) as node:
            found = play(node, round_trips=1, max_sim_s=40.0)
    _handed_over(found)
