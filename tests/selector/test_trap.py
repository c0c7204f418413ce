"""The trap module: looks, predictions, the foot on the ball's side in time, no flailing at a
ball out of reach; the fixed-line baseline; bad requests refused."""

from __future__ import annotations

import pytest

from schemas.commands import PrimitiveCommand, PrimitiveStatus
from schemas.cues import VisionCues
from schemas.learning import ModuleRequest, SelectorDecision
from services.models.names import TRAP_MODEL
from services.models.nets import mlp
from services.models.trap_predictor import Prediction, ReachCalibration, TrapPredictor
from services.selector.module import Out
from services.selector.trap import TrapConfig, TrapSelector
from tests.learner.approach_fakes import blob, frame
from tests.learner.test_trapping import _humanoid

REACH = ReachCalibration(70.0, -200.0, 90.0, 200.0, 0.05, 8.0)


def _predicting(u_px: float, time_left_s: float) -> TrapPredictor:
    """A predictor that always says the ball arrives at ``u_px`` in ``time_left_s``."""
    predictor = TrapPredictor((160.0, 120.0), 1.0, mlp(8, 2), reach=REACH)
    predictor.predict = lambda observation: Prediction(u_px, time_left_s)  # type: ignore[method-assign]
    return predictor


def _cues(seq: int, ball: tuple[float, float] | None) -> VisionCues:
    return frame(seq, [blob("ball", ball, flow_px=(0.0, 2.0))] if ball else [])


def _done(selector: TrapSelector, command: Out, ball: tuple[float, float] | None) -> list[Out]:
    assert isinstance(command, PrimitiveCommand)
    selector.on_cues(_cues(command.seq, ball))
    status = PrimitiveStatus(
        robot="hoap1", command_seq=command.seq, primitive=command.primitive, state="done"
    )
    return selector.on_status(status)


def _run(selector: TrapSelector, module: str, balls: list[tuple[float, float]]) -> list[Out]:
    """Start ``module`` and answer each look with a frame of the ball at the next place."""
    [command] = selector.on_request(ModuleRequest(robot="hoap1", module=module, trial=0))
    out: list[Out] = []
    for ball in balls:
        out = _done(selector, command, ball)
        commands = [o for o in out if isinstance(o, PrimitiveCommand)]
        if not commands:
            return out
        command = commands[-1]
        if command.primitive.startswith("trap_"):
            return out
    return out


def test_a_ball_due_left_soon_is_trapped_with_the_left_foot_reaching_out() -> None:
    selector = TrapSelector(_humanoid())
    selector.set_model(TRAP_MODEL, _predicting(u_px=60.0, time_left_s=0.5))
    out = _run(selector, "trap", [(60.0, 40.0), (60.0, 50.0)])
    decision, command = out[-2:]
    assert isinstance(command, PrimitiveCommand) and command.primitive == "trap_left"
    assert abs(command.params["reach"] - 0.05) < 1e-9
    assert isinstance(decision, SelectorDecision) and decision.chosen == "trap_left"
    [hold] = _done(selector, command, (60.0, 85.0))
    assert isinstance(hold, PrimitiveCommand) and hold.primitive == "idle"
    [end] = _done(selector, hold, (60.0, 85.4))
    assert isinstance(end, SelectorDecision) and end.outcome == "trapped"


def test_the_trap_ends_trapped_only_for_a_ball_seen_still_where_it_was_trapped() -> None:
    """Deflected: still rolling after the trap, then lying still up the image (it bounced
    off): not trapped."""
    selector = TrapSelector(_humanoid())
    selector.set_model(TRAP_MODEL, _predicting(u_px=60.0, time_left_s=0.5))
    command = _run(selector, "trap", [(60.0, 40.0), (60.0, 50.0)])[-1]
    for ball in [(60.0, 45.0), (60.0, 38.0)]:
        [command] = _done(selector, command, ball)
        assert isinstance(command, PrimitiveCommand) and command.primitive == "idle"
    [end] = _done(selector, command, (60.0, 38.5))
    assert isinstance(end, SelectorDecision) and end.outcome == "unreachable"


@pytest.mark.parametrize("module", ["trap", "trap_fixed_line"])
def test_a_ball_that_is_not_coming_is_never_trapped(module: str) -> None:
    """Lying still (or rolling away) with the predictor saying it is due, or past the fixed
    line: watched, no trap, and after wait_s the module ends ``ball_never_came``."""
    selector = TrapSelector(_humanoid())
    selector.set_model(TRAP_MODEL, _predicting(u_px=60.0, time_left_s=0.5))
    out = _run(selector, module, [(60.0, 100.0)] * 30)
    assert not any(isinstance(o, PrimitiveCommand) and o.primitive != "idle" for o in out)
    assert isinstance(out[-1], SelectorDecision) and out[-1].outcome == "ball_never_came"


def test_a_ball_due_right_later_is_watched_before_the_right_trap() -> None:
    selector = TrapSelector(_humanoid())
    selector.set_model(TRAP_MODEL, _predicting(u_px=92.0, time_left_s=2.0))
    out = _run(selector, "trap", [(92.0, 40.0), (92.0, 45.0)])
    logged, look = out
    assert isinstance(logged, SelectorDecision) and logged.reason == "predict"
    assert isinstance(look, PrimitiveCommand) and look.primitive == "idle"
    selector.set_model(TRAP_MODEL, _predicting(u_px=92.0, time_left_s=0.6))
    out = _done(selector, look, (92.0, 60.0))
    assert isinstance(out[-1], PrimitiveCommand) and out[-1].primitive == "trap_right"


def test_a_ball_far_out_of_reach_ends_the_module_without_a_trap() -> None:
    selector = TrapSelector(_humanoid())
    selector.set_model(TRAP_MODEL, _predicting(u_px=5.0, time_left_s=0.5))
    out = _run(selector, "trap", [(20.0, 40.0), (15.0, 50.0), (10.0, 60.0)])
    assert not any(isinstance(o, PrimitiveCommand) for o in out)
    assert isinstance(out[-1], SelectorDecision) and out[-1].reason == "unreachable"


def test_the_fixed_line_baseline_traps_with_the_nearer_foot_once_the_ball_crosses() -> None:
    selector = TrapSelector(_humanoid())
    out = _run(selector, "trap_fixed_line", [(100.0, 30.0), (100.0, 50.0), (100.0, 80.0)])
    command = out[-1]
    assert isinstance(command, PrimitiveCommand) and command.primitive == "trap_right"
    assert command.params["reach"] == 0.0


def test_a_trap_without_a_predictor_or_for_another_module_is_refused() -> None:
    selector = TrapSelector(_humanoid())
    [stop] = selector.on_request(ModuleRequest(robot="hoap1", module="trap", trial=0))
    assert isinstance(stop, SelectorDecision) and "no trap predictor" in stop.reason
    assert selector.on_request(ModuleRequest(robot="hoap1", module="kick", trial=0)) == []
    assert selector.module is None


def _frame(seq: int, ball: tuple[float, float], knee_v_px: float) -> VisionCues:
    """A still ball and the partner's knee at row ``knee_v_px``."""
    return frame(seq, [blob("ball", ball, flow_px=(0.0, 0.0)), blob("knee", (80.0, knee_v_px))])


def test_a_receiver_steps_back_while_its_partner_stands_nearer_than_at_the_start() -> None:
    """The partner first seen at row 30; with the ball lying still and the partner's knees
    4 px lower, the look is followed by a back step; back where it was, by looks (the rule
    without the robot's own steps: whoever moved)."""
    selector = TrapSelector(_humanoid(), TrapConfig(home_own_steps=False))
    selector.set_model(TRAP_MODEL, _predicting(u_px=60.0, time_left_s=3.0))
    [command] = selector.on_request(ModuleRequest(robot="hoap1", module="trap", trial=0))
    chosen = []
    for knee_v_px in (30.0, 30.0, 34.0, 31.0):
        assert isinstance(command, PrimitiveCommand)
        selector.on_cues(_frame(command.seq, (60.0, 40.0), knee_v_px))
        status = PrimitiveStatus(
            robot="hoap1", command_seq=command.seq, primitive=command.primitive, state="done"
        )
        command = selector.on_status(status)[-1]
        assert isinstance(command, PrimitiveCommand)
        chosen.append(command.primitive)
    assert chosen[0] == chosen[1] == chosen[3] == "idle"
    assert chosen[2].startswith("back_step_")
