"""End to end over zenoh: a few kicks learned and judged, a few rolls watched and trapped, with
every service its own process, as ``visuomotor eval kick`` and ``eval trap`` run them."""

from __future__ import annotations

from pathlib import Path

import pytest

from orchestrator.kick.commands import KickSettings
from orchestrator.kick.evaluate import run as run_kick
from orchestrator.trap.commands import TrapSettings
from orchestrator.trap.evaluate import run as run_trap
from services.models.kick_net import KickNet
from services.models.names import KICK_MODEL, TRAP_MODEL
from services.models.trap_predictor import TrapPredictor
from services.runtime.model_store import ModelStore

pytestmark = [pytest.mark.slow, pytest.mark.timeout(900)]


def test_kicks_over_the_bus_teach_the_kick_net_and_are_judged(tmp_path: Path) -> None:
    result = run_kick(KickSettings("hoap1", trials=2, learn_trials=3, seed=5), tmp_path)
    curve = result["learning_curve_px"]
    assert isinstance(curve, list) and len(curve) == 3
    assert all(e is not None and e >= 0.0 for e in curve), "every learning kick was seen"
    assert result["falls"] == 0
    net = ModelStore(tmp_path / "models").latest("hoap1", KICK_MODEL, KickNet.from_bytes)
    assert net is not None and len(net.samples) == 3
    assert (tmp_path / "kick_curve_hoap1.png").exists()


def test_rolls_over_the_bus_train_the_trap_predictor_and_are_trapped(tmp_path: Path) -> None:
    result = run_trap(
        TrapSettings("hoap2", trials=2, unreachable=0, learn_rolls=4, seed=5), tmp_path
    )
    assert result["rolls"] == 2 and result["falls"] == 0
    predictor = ModelStore(tmp_path / "models").latest(
        "hoap2", TRAP_MODEL, TrapPredictor.from_bytes
    )
    assert predictor is not None and predictor.reach is not None
    assert predictor.metrics["rolls"] >= 3, "the watched rolls became samples"
    assert (tmp_path / "trap_errors_hoap2.png").exists()
