"""The pass's module state machine on scripted decisions and cues: a full pass, a lost ball, a
ball out of reach of both, a missed trap, a silent module, another robot's messages."""

from __future__ import annotations

from schemas.learning import (
    BehaviorSeen,
    BehaviorState,
    ModuleRequest,
    SelectorDecision,
    TeamMessage,
)
from schemas.modules import MODULE_SETS, ModuleSet, Outcome, Role
from services.behavior.core import BehaviorConfig, Out, PassBehavior
from tests.learner.approach_fakes import blob, frame

LEARNED = MODULE_SETS[ModuleSet.learned]
APPROACH, KICK, RECEIVE = LEARNED[Role.approach], LEARNED[Role.kick], LEARNED[Role.receive]


def _modules(out: list[Out]) -> list[str]:
    return [o.module for o in out if isinstance(o, ModuleRequest)]


def _told(out: list[Out]) -> list[Out]:
    """What the behavior said but its team talk."""
    return [o for o in out if not isinstance(o, TeamMessage)]


def _end(
    robot: str, module: str, outcome: Outcome | None, chosen: str = "", reason: str = ""
) -> SelectorDecision:
    """A selector decision: a module's end with ``outcome``, or (None) a step of it."""
    return SelectorDecision(
        robot=robot, module=module, outcome=outcome, chosen=chosen, reason=reason
    )


def test_a_full_pass_kicker_and_receiver() -> None:
    kicker, receiver = PassBehavior("hoap1", 120), PassBehavior("hoap2", 120)
    assert _modules(kicker.start()) == [APPROACH] and _modules(receiver.start()) == [RECEIVE]
    assert _modules(kicker.on_decision(_end("hoap1", APPROACH, Outcome.arrived))) == [KICK]
    start = _end("hoap1", KICK, None, chosen="kick_left")
    assert kicker.on_decision(start) == [], "the kick's start is no end"
    out = kicker.on_decision(_end("hoap1", KICK, Outcome.kicked, chosen="kick_left"))
    assert _modules(out) == [RECEIVE]
    state = next(o for o in out if isinstance(o, BehaviorState))
    assert state.state == RECEIVE and "kicked" in state.reason
    predict = _end("hoap2", RECEIVE, None, reason="predict")
    assert receiver.on_decision(predict) == []
    assert _modules(receiver.on_decision(_end("hoap2", RECEIVE, Outcome.trapped))) == [APPROACH]


def test_the_hand_set_baseline_asks_for_the_baseline_modules() -> None:
    roles = MODULE_SETS[ModuleSet.hand_set]
    kicker = PassBehavior("hoap1", 120, BehaviorConfig(modules=ModuleSet.hand_set))
    assert _modules(kicker.start()) == [roles[Role.approach]]
    arrived = _end("hoap1", roles[Role.approach], Outcome.arrived)
    assert _modules(kicker.on_decision(arrived)) == [roles[Role.kick]]
    kicked = _end("hoap1", roles[Role.kick], Outcome.kicked, chosen="kick_left")
    assert _modules(kicker.on_decision(kicked)) == [roles[Role.receive]]


def test_a_lost_ball_is_searched_for_then_resumed_or_given_up() -> None:
    robot = PassBehavior("hoap1", 120)
    robot.start()
    lost = _end("hoap1", APPROACH, Outcome.ball_lost)
    assert _modules(robot.on_decision(lost)) == ["search"]
    assert _modules(robot.on_decision(_end("hoap1", "search", Outcome.found))) == [APPROACH]
    robot.on_decision(lost)
    gave_up = robot.on_decision(_end("hoap1", "search", Outcome.not_found))
    assert _modules(gave_up) == [RECEIVE]
    lost_receiving = _end("hoap1", RECEIVE, Outcome.ball_lost)
    assert _modules(robot.on_decision(lost_receiving)) == ["search"]
    assert _modules(robot.on_decision(_end("hoap1", "search", Outcome.found))) == [RECEIVE]


def test_a_kick_with_the_partner_out_of_view_searches_for_it_then_approaches() -> None:
    robot = PassBehavior("hoap1", 120)
    robot.start()
    robot.on_decision(_end("hoap1", APPROACH, Outcome.arrived))
    unseen = robot.on_decision(_end("hoap1", KICK, Outcome.partner_lost))
    assert _modules(unseen) == ["search_partner"]
    assert _modules(robot.on_decision(_end("hoap1", "search_partner", Outcome.found))) == [APPROACH]


def test_an_approach_is_asked_to_end_after_its_steps_and_then_backs_off() -> None:
    robot = PassBehavior("hoap1", 120, BehaviorConfig(approach_max_steps=3))
    [request] = [o for o in robot.start() if isinstance(o, ModuleRequest)]
    assert request.max_steps == 3
    step = _end("hoap1", APPROACH, None, chosen="side_step_left")
    assert robot.on_decision(step) == [], "a step is no end"
    ran_out = robot.on_decision(
        _end("hoap1", APPROACH, Outcome.no_arrival, reason="no arrival in 3 steps")
    )
    [back_off] = [o for o in ran_out if isinstance(o, ModuleRequest)]
    assert back_off.module == "back_off" and back_off.max_steps == 0
    again = robot.on_decision(_end("hoap1", "back_off", Outcome.backed_off))
    assert _modules(again) == [APPROACH]


def test_each_commands_last_frame_is_acknowledged_with_the_newest_trial() -> None:
    """The selector decides a command's next primitive only once the behavior has weighed its
    last frame: every last frame of its own robot is answered, whatever the module."""
    robot = PassBehavior("hoap1", 120)
    last = frame(7, [blob("ball", (60, 100))])
    [seen] = _told(robot.on_cues(last))
    assert isinstance(seen, BehaviorSeen) and (seen.command_seq, seen.trial) == (7, 0)
    robot.start()
    assert robot.on_cues(last)[-1] == seen.model_copy(update={"trial": 1})
    assert _told(robot.on_cues(frame(7, [blob("ball", (60, 100))], last=False))) == []
    assert robot.on_cues(frame(7, [], robot="hoap2")) == []


def test_an_approach_that_fails_is_retried_then_given_up() -> None:
    robot = PassBehavior("hoap1", 120)
    robot.start()
    failed = _end("hoap1", APPROACH, Outcome.no_candidate)
    assert [_modules(robot.on_decision(failed)) for _ in range(3)] == [[APPROACH]] * 3
    assert _modules(robot.on_decision(failed)) == [RECEIVE]


def test_a_missed_or_unreachable_ball_is_waited_for_again() -> None:
    robot = PassBehavior("hoap2", 120)
    robot.start()
    for outcome in (Outcome.unreachable, Outcome.ball_never_came):
        assert _modules(robot.on_decision(_end("hoap2", RECEIVE, outcome))) == [RECEIVE]


def test_a_silent_module_is_asked_for_again_as_a_new_trial() -> None:
    robot = PassBehavior("hoap1", 120)
    [_, first] = robot.start()
    assert _told(robot.on_cues(frame(1, [], stamp_s=30.0, last=False))) == []
    [_, again] = _told(robot.on_cues(frame(1, [], stamp_s=61.0, last=False)))
    assert isinstance(first, ModuleRequest) and isinstance(again, ModuleRequest)
    assert again.module == APPROACH and again.trial > first.trial


def test_another_robots_messages_and_a_stopped_machine_do_nothing() -> None:
    robot = PassBehavior("hoap1", 120)
    robot.start()
    assert robot.on_decision(_end("hoap2", APPROACH, Outcome.arrived)) == []
    assert robot.on_cues(frame(1, [], stamp_s=100.0).model_copy(update={"robot": "hoap2"})) == []
    assert _modules(robot.stop()) == ["stop"] and robot.stop() == []
    assert robot.on_decision(_end("hoap1", APPROACH, Outcome.arrived)) == []
