"""End to end over zenoh: both robots learn, then their two brains play on one sim, on one host
and split over three (the sim on one, each brain on its own, three routers).

With small models a pass is not certain; what must hold is the hand-over: the first kicker
approaches and kicks at its partner, and the partner, receiving, puts out a trap and then goes
for the ball. With the models `run pass` learns, one round trip with each host in its own
Linux network namespace is the one-host round trip, decision for decision (lockstep: the same
seed gives the same run however the services are deployed). Any two bodies play: the pair
reversed, and a spec copied under a new name, with no code of theirs."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
from contextlib import ExitStack
from pathlib import Path

import pytest

from orchestrator.paths import REPO
from orchestrator.rally import graph
from orchestrator.rally.experiment import WORLD, Play, play, rally_on_graph
from orchestrator.rally.experiment import variables as rally_variables
from orchestrator.rally.learn import learn_humanoid
from orchestrator.rally.pair import DEFAULT_PAIR, Body, Pair, names
from orchestrator.rally.run import learn_both
from orchestrator.zenoh_graph import attached, free_port
from tests import netns
from tests.processes import VISUOMOTOR, hosts_file, visuomotor_up

pytestmark = [pytest.mark.slow, pytest.mark.timeout(1800)]
ROBOTS = names(DEFAULT_PAIR)
PROCESSES = graph.processes(DEFAULT_PAIR)
SPLIT = {"sim": ["sim-pass"], **{r: [f"{s}-{r}" for s in graph.BRAINS] for r in ROBOTS}}


@pytest.fixture(scope="module")
def store(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """Both robots' small models."""
    tmp = tmp_path_factory.mktemp("learned")
    for robot in ROBOTS:
        learn_humanoid(robot, 1, tmp / "models", tmp / robot, babble=150, kicks=6, rolls=8)
    return tmp / "models"


@pytest.fixture(scope="module")
def full_store(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """Both robots' models at `run pass`'s budgets, learned at once (about 8 minutes)."""
    tmp = tmp_path_factory.mktemp("full")
    learn_both(1, tmp / "models", tmp, {"babble": 500, "kicks": 30, "rolls": 40})
    return tmp / "models"


def _handed_over(found: Play, robots: tuple[str, str] = ROBOTS) -> None:
    first, second = robots
    assert found.rally.passes and found.rally.passes[0].kicker == first, found.rally.ended_by
    trapped = [d for d in found.decisions if d.robot == second and d.reason == "trap"]
    assert trapped, "the receiver put out a trap"
    went = [s for s in found.timeline if s.robot == second and s.module == "approach"]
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


def test_a_round_trip_with_each_host_in_its_own_namespace_is_the_one_host_run(
    full_store: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    why = netns.unavailable()
    if why:
        pytest.skip(why)
    one = rally_on_graph(1, full_store, tmp_path / "one", round_trips=1, max_sim_s=120.0)
    assert one.rally.round_trips == 1, one.rally.ended_by
    env = dict(os.environ, **rally_variables(1, full_store))
    with netns.namespaces(list(SPLIT)) as made, ExitStack() as stack:
        routers = {name: f"tcp/{address}:7447" for name, (_, address) in made.items()}
        path = hosts_file(tmp_path, SPLIT, routers)
        monkeypatch.setenv("VM_ZENOH_ENDPOINT", routers["sim"])
        for name, (ns, _) in made.items():
            args = ["--hosts", str(path), "--host", name]
            log = tmp_path / f"{name}.log"
            stack.enter_context(visuomotor_up(args, env, log, ["ip", "netns", "exec", ns]))
        with attached(WORLD, ROBOTS[0], list(PROCESSES)) as node:
            three = play(node, round_trips=1, max_sim_s=120.0)
    assert three.rally.round_trips == 1, three.rally.ended_by
    for robot in ROBOTS:
        mine = [d for d in three.decisions if d.robot == robot]
        assert mine == [d for d in one.decisions if d.robot == robot], robot


def test_the_pair_reversed_runs_hoap2_kicking_first(store: Path, tmp_path: Path) -> None:
    """`run pass --robots hoap2,hoap1`: hoap2 starts by the ball and kicks first."""
    command = [VISUOMOTOR, "run", "pass", "--robots", "hoap2,hoap1", "--models", str(store)]
    command += ["--seed", "1", "--round-trips", "1", "--max-sim-s", "40", "--json"]
    command += ["--run-dir", str(tmp_path / "run")]
    done = subprocess.run(command, capture_output=True, text=True, timeout=1200, check=True)
    rally = json.loads(done.stdout.strip().splitlines()[-1])
    report = json.loads((tmp_path / "run" / "report.json").read_text())
    assert report["passes"] and report["passes"][0]["kicker"] == "hoap2", rally["ended_by"]
    assert report["passes"][0]["receiver"] == "hoap1"
    assert rally["falls"] == 0


def test_a_spec_copied_under_a_new_name_learns_and_plays(store: Path, tmp_path: Path) -> None:
    """hoap1's spec as ``hoap3`` in a file of its own learns and plays the first kicker."""
    spec = tmp_path / "hoap3.toml"
    text = (REPO / "sim" / "robots" / "hoap1.toml").read_text()
    spec.write_text(text.replace('name = "hoap1"', 'name = "hoap3"', 1))
    models = tmp_path / "models"
    shutil.copytree(store / "hoap2", models / "hoap2")
    new = Body("hoap3", str(spec))
    learn_humanoid("hoap3", 1, models, tmp_path / "hoap3", 150, 6, 8, spec=new.spec)
    pair: Pair = (new, DEFAULT_PAIR[1])
    found = rally_on_graph(1, models, tmp_path / "rally", 1, 40.0, pair=pair)
    _handed_over(found, names(pair))
