"""Same seed, same bytes: the zenoh graph learns what the in-process graph learns (the short
version of ``benchmarks/determinism.py``)."""

from __future__ import annotations

from pathlib import Path

import pytest

from orchestrator.paths import DEFAULT_COMPOSE
from orchestrator.sketch.run import SketchGraph, graph
from tests.sketch.test_delivery_order import SEED, OnZenoh, short_run


@pytest.mark.slow
@pytest.mark.zenoh
@pytest.mark.timeout(600)
def test_the_zenoh_graph_learns_the_same_bytes(tmp_path: Path) -> None:
    local = short_run(SketchGraph(tmp_path / "local", SEED))
    with graph(DEFAULT_COMPOSE, tmp_path / "zenoh", SEED) as node:
        over_bus = short_run(OnZenoh(node, tmp_path / "zenoh" / "models"))
    assert over_bus == local
