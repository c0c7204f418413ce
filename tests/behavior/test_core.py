"""The pass's module state machine on scripted decisions and cues: a full pass, a lost ball, a
ball out of reach of both, a missed trap, a silent module, another robot's messages."""

from __future__ import annotations

from schemas.learning import BehaviorState, ModuleRequest, SelectorDecision
from services.behavior.core import APPROACH, KICK, RECEIVE, Out, PassBehavior
from tests.learner.approach_fakes import blob, frame


def _modules(out: list[Out]) -> list[str]:
    return [o.module for o in out if isinstance(o, ModuleRequest)]


def _end(robot: str, module: str, reason: str, chosen: str = "") -> SelectorDecision:
    return SelectorDecision(robot=robot, module=module, reason=reason, chosen=chosen)


def test_a_full_pass_kicker_and_receiver() -> None:
    kicker, receiver = PassBehavior("hoap1", 120), PassBehavior("hoap2", 120)
    assert _modules(kicker.start()) == [APPROACH] and _modules(receiver.start()) == [RECEIVE]
    assert _modules(kicker.on_decision(_end("hoap1", APPROACH, "arrived: left"))) == [KICK]
    start = _end("hoap1", KICK, "kick", chosen="kick_left")
    assert kicker.on_decision(start) == [], "the kick's start is no end"
    out = kicker.on_decision(_end("hoap1", KICK, "kicked", chosen="kick_left"))
    assert _modules(out) == [RECEIVE]
    state = next(o for o in out if isinstance(o, BehaviorState))
    assert state.state == RECEIVE and "kicked" in state.reason
    predict = _end("hoap2", RECEIVE, "predict")
    assert receiver.on_decision(predict) == []
    assert _modules(receiver.on_decision(_end("hoap2", RECEIVE, "trapped"))) == [APPROACH]


def test_a_lost_ball_is_searched_for_then_given_up() -> None:
    robot = PassBehavior("hoap1", 120)
    robot.start()
    lost = _end("hoap1", APPROACH, "search: ball not seen")
    assert [_modules(robot.on_decision(lost)) for _ in range(3)] == [[APPROACH]] * 3
    assert _modules(robot.on_decision(lost)) == [RECEIVE]


def test_a_missed_or_unreachable_ball_is_waited_for_again() -> None:
    robot = PassBehavior("hoap2", 120)
    robot.start()
    for reason in ("unreachable", "search: ball not seen"):
        assert _modules(robot.on_decision(_end("hoap2", RECEIVE, reason))) == [RECEIVE]


def test_a_ball_lying_still_near_a_receiver_is_fetched() -> None:
    robot = PassBehavior("hoap2", 120)
    robot.start()
    far = [frame(1, [blob("ball", (80.0, 30.0))], t / 10, robot="hoap2") for t in range(50)]
    assert not any(robot.on_cues(c) for c in far), "a still ball far off is the partner's"
    near = [frame(1, [blob("ball", (80.0, 90.0))], 5 + t / 10, robot="hoap2") for t in range(40)]
    outs = [robot.on_cues(c) for c in near]
    fetched = [i for i, out in enumerate(outs) if _modules(out) == [APPROACH]]
    assert fetched and fetched[0] >= 30, "after 3 s lying still"


def test_a_silent_module_is_asked_for_again_as_a_new_trial() -> None:
    robot = PassBehavior("hoap1", 120)
    [_, first] = robot.start()
    assert robot.on_cues(frame(1, [], stamp_s=30.0)) == []
    [_, again] = robot.on_cues(frame(1, [], stamp_s=61.0))
    assert isinstance(first, ModuleRequest) and isinstance(again, ModuleRequest)
    assert again.module == APPROACH and again.trial > first.trial


def test_another_robots_messages_and_a_stopped_machine_do_nothing() -> None:
    robot = PassBehavior("hoap1", 120)
    robot.start()
    assert robot.on_decision(_end("hoap2", APPROACH, "arrived")) == []
    assert robot.on_cues(frame(1, [], stamp_s=100.0).model_copy(update={"robot": "hoap2"})) == []
    assert _modules(robot.stop()) == ["stop"] and robot.stop() == []
    assert robot.on_decision(_end("hoap1", APPROACH, "arrived")) == []
