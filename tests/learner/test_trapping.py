"""The trap learner: shown traps give the arrival row and the reach calibration; watched rolls
give arrival samples; training stores the predictor with the calibration."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from schemas.commands import ParamSpec, PrimitiveCommand, PrimitiveSpec, PrimitiveStatus
from schemas.cues import VisionCues
from schemas.tasks import TaskReport, TaskRequest
from services.learner.trapping import TrapLearner
from services.models.names import TRAP_MODEL
from services.models.trap_predictor import TrapPredictor
from services.runtime.outputs import Stored
from tests.learner.approach_fakes import blob, description, frame

torch.set_num_threads(1)
REACH = ParamSpec(name="reach", min=0.0, max=0.05, unit="m", meaning="out")


def _humanoid():  # type: ignore[no-untyped-def]
    base = description()
    traps = [
        PrimitiveSpec(name=f"trap_{s}", module="trap", params=[REACH]) for s in ("left", "right")
    ]
    return base.model_copy(update={"primitives": [*base.primitives, *traps]})


def _cues(seq: int, t_s: float, ball: tuple[float, float] | None, last: bool) -> VisionCues:
    return frame(seq, [blob("ball", ball)] if ball else [], stamp_s=t_s, last=last)


def _finish(learner: TrapLearner, look: PrimitiveCommand, frames: list[VisionCues]) -> list:  # type: ignore[type-arg]
    """The look's frames, then its ``done``: what the learner answers."""
    for cues in frames:
        learner.on_cues(cues)
    status = PrimitiveStatus(
        robot="hoap1", command_seq=look.seq, primitive=look.primitive, state="done"
    )
    return learner.on_status(status)


def _task(task: str, episode: int) -> TaskRequest:
    return TaskRequest(robot="hoap1", task=task, episode=episode)  # type: ignore[arg-type]


def _start(learner: TrapLearner, task: str, episode: int) -> PrimitiveCommand:
    """A look-and-watch task: the look it starts with."""
    [look] = learner.on_task(_task(task, episode))
    assert isinstance(look, PrimitiveCommand)
    return look


@pytest.fixture
def calibrated() -> TrapLearner:
    """Shown: the left foot's ball at u 70 / 60 (reach 0 / 0.05 m), the right's at 90 / 100."""
    learner = TrapLearner(_humanoid())
    for episode, u in enumerate((70.0, 60.0, 90.0, 100.0)):
        look = _start(learner, "trap_calibrate", episode)
        [report] = _finish(learner, look, [_cues(look.seq, 0.0, (u, 85.0), True)])
        assert isinstance(report, TaskReport) and report.reason == "shown"
    return learner


def test_the_shown_traps_give_the_arrival_row_and_each_foots_reach(calibrated) -> None:  # type: ignore[no-untyped-def]
    assert calibrated.arrival_row_px == 85.0
    reach = calibrated.calibration()
    assert reach.left_u_px == pytest.approx(70.0) and reach.left_px_per_m == pytest.approx(-200.0)
    assert reach.right_px_per_m == pytest.approx(200.0) and reach.max_reach_m == 0.05


def test_watched_rolls_train_a_predictor_stored_with_the_calibration(calibrated) -> None:  # type: ignore[no-untyped-def]
    rng = np.random.default_rng(0)
    for roll in range(12):
        look = _start(calibrated, "trap_watch", 10 + roll)
        u0, du = rng.uniform(40, 120), rng.uniform(-10, 10)
        t = np.arange(0.0, 3.0, 0.1)
        frames = [_cues(look.seq, s, (u0 + du * s, 30.0 + 25.0 * s), s == t[-1]) for s in t]
        [report] = _finish(calibrated, look, frames)
        assert report.reason == "watched" and report.metrics["samples"] > 5
    stored, report = calibrated.on_task(_task("trap_train", 99))
    assert isinstance(stored, Stored) and stored.model_name == TRAP_MODEL
    predictor = TrapPredictor.from_bytes(stored.payload)
    assert predictor.reach is not None and predictor.reach.left_u_px == pytest.approx(70.0)
    assert report.reason == "trained" and predictor.metrics["rolls"] == 12


def test_training_before_calibration_or_rolls_is_refused_not_crashed() -> None:
    learner = TrapLearner(_humanoid())
    [report] = learner.on_task(_task("trap_train", 0))
    assert isinstance(report, TaskReport) and not report.finished and "no rolls" in report.reason
    look = _start(learner, "trap_watch", 1)
    [report] = _finish(learner, look, [_cues(look.seq, 0.0, (80.0, 40.0), True)])
    assert not report.finished and "not calibrated" in report.reason
