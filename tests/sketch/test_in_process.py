"""The sketch's services in one process (``--in-process``): stage 1 runs over the in-memory
bus, and one seed gives one result."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from orchestrator.sketch.experiment import Experimenter, Start
from orchestrator.sketch.run import ROBOT, WORLD, SketchGraph
from services.models.motion_basis import MotionBasis
from services.models.names import BASIS_MODEL
from services.runtime.model_store import ModelStore


def _wander(run_dir: Path, seed: int) -> MotionBasis:
    graph = SketchGraph(run_dir, seed)
    try:
        ex = Experimenter(graph.orchestrator, WORLD, ROBOT, pump=graph.pump)
        report = ex.wander(Start((-1.0, 0.0), 0.0), 50, seed, lambda _: None)
        assert report.finished and report.metrics["K"] >= 1
    finally:
        graph.close()
    basis = ModelStore(run_dir / "models").latest(ROBOT, BASIS_MODEL, MotionBasis.from_bytes)
    assert basis is not None
    return basis


def test_stage_one_in_process_is_the_same_for_the_same_seed(tmp_path: Path) -> None:
    first = _wander(tmp_path / "a", 3)
    again = _wander(tmp_path / "b", 3)
    np.testing.assert_array_equal(first.flows_px, again.flows_px)
    np.testing.assert_array_equal(first.coefficients, again.coefficients)
