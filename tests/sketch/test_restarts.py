"""A brain killed mid-run is restarted, the experimenter runs the cut step again, and the run
learns what an uninterrupted run of the same seed learns (in process, kills by round)."""

from __future__ import annotations

import hashlib
from pathlib import Path

import numpy as np
import pytest

from orchestrator.sketch.experiment import Episode, Experimenter, Start
from orchestrator.sketch.phases import pursuit_start
from orchestrator.sketch.run import ROBOT, WORLD, SketchGraph
from services.models.names import q_model
from services.runtime.model_store import ModelStore

SEED = 2


def _run(run_dir: Path, kill: tuple[str, int] | None = None) -> tuple[list[Episode], str, int, int]:
    """Stage 1 and three pursuit episodes; ``kill`` = (service, round) kills that service then
    and restarts it 40 rounds later. Returns the episodes, the newest pursuit table's sha256,
    the rounds pumped and the steps run again."""
    graph = SketchGraph(run_dir, SEED)
    rounds = [0]

    def pump() -> None:
        rounds[0] += 1
        if kill is not None and rounds[0] == kill[1]:
            graph.kill(kill[0])
        if kill is not None and rounds[0] == kill[1] + 40:
            graph.restart(kill[0])
        graph.pump()

    try:
        ex = Experimenter(graph.orchestrator, WORLD, ROBOT, pump=pump)
        ex.wander(Start((-1.0, 0.0), 0.0), 40, SEED, lambda _: None)
        rng = np.random.default_rng(SEED)
        episodes = [
            ex.episode("pursue", pursuit_start(rng, 0.3), 4.0, True, 0.3, SEED + i)
            for i in range(3)
        ]
    finally:
        graph.close()
    table = ModelStore(run_dir / "models").latest(ROBOT, q_model("pursue"))
    assert table is not None
    return episodes, hashlib.sha256(table).hexdigest(), rounds[0], ex.restarts.replays


@pytest.fixture(scope="module")
def uninterrupted(tmp_path_factory: pytest.TempPathFactory) -> tuple[list[Episode], str, int]:
    episodes, table, rounds, replays = _run(tmp_path_factory.mktemp("clean"))
    assert replays == 0
    return episodes, table, rounds


@pytest.mark.parametrize(
    ("service", "when"),
    [
        ("qlearner", 0.7),
        pytest.param("vision", 0.8, marks=pytest.mark.slow),
        pytest.param("learner", 0.2, marks=pytest.mark.slow),
    ],
)
def test_a_killed_brain_is_restarted_and_the_run_learns_the_same(
    tmp_path: Path, uninterrupted: tuple[list[Episode], str, int], service: str, when: float
) -> None:
    episodes, table, rounds = uninterrupted
    cut, cut_table, _, replays = _run(tmp_path, (service, int(rounds * when)))
    assert replays >= 1, "the kill cut a step, and it was run again"
    assert cut_table == table
    assert [(e.outcome, e.actions, e.sim_s, e.trajectory_xy_m[-1]) for e in cut] == [
        (e.outcome, e.actions, e.sim_s, e.trajectory_xy_m[-1]) for e in episodes
    ]
