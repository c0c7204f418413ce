"""The pass's module state machine on scripted decisions and cues: a full pass, a lost ball, a
ball out of reach of both, a missed trap, a silent module, another robot's messages."""

from __future__ import annotations

from schemas.learning import BehaviorSeen, BehaviorState, ModuleRequest, SelectorDecision
from services.behavior.core import MODULE_SETS, BehaviorConfig, Out, PassBehavior
from tests.learner.approach_fakes import blob, frame

APPROACH, KICK, RECEIVE = MODULE_SETS["learned"]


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


def test_the_hand_set_baseline_asks_for_the_baseline_modules() -> None:
    roles = MODULE_SETS["hand_set"]
    kicker = PassBehavior("hoap1", 120, BehaviorConfig(modules="hand_set"))
    assert _modules(kicker.start()) == [roles.approach]
    arrived = _end("hoap1", roles.approach, "arrived: left")
    assert _modules(kicker.on_decision(arrived)) == [roles.kick]
    kicked = _end("hoap1", roles.kick, "kicked", chosen="kick_left")
    assert _modules(kicker.on_decision(kicked)) == [roles.receive]


def test_a_lost_ball_is_searched_for_then_resumed_or_given_up() -> None:
    robot = PassBehavior("hoap1", 120)
    robot.start()
    lost = _end("hoap1", APPROACH, "search: ball not seen")
    assert _modules(robot.on_decision(lost)) == ["search"]
    assert _modules(robot.on_decision(_end("hoap1", "search", "found"))) == [APPROACH]
    robot.on_decision(lost)
    gave_up = robot.on_decision(_end("hoap1", "search", "search: not found"))
    assert _modules(gave_up) == [RECEIVE]
    lost_receiving = _end("hoap1", RECEIVE, "search: ball not seen")
    assert _modules(robot.on_decision(lost_receiving)) == ["search"]
    assert _modules(robot.on_decision(_end("hoap1", "search", "found"))) == [RECEIVE]


def test_a_kick_with_the_partner_out_of_view_searches_for_it_then_approaches() -> None:
    robot = PassBehavior("hoap1", 120)
    robot.start()
    robot.on_decision(_end("hoap1", APPROACH, "arrived: left"))
    unseen = robot.on_decision(_end("hoap1", KICK, "search: partner not seen"))
    assert _modules(unseen) == ["search_partner"]
    assert _modules(robot.on_decision(_end("hoap1", "search_partner", "found"))) == [APPROACH]


def test_an_approach_is_asked_to_end_after_its_steps_and_then_backs_off() -> None:
    robot = PassBehavior("hoap1", 120, BehaviorConfig(approach_max_steps=3))
    [request] = [o for o in robot.start() if isinstance(o, ModuleRequest)]
    assert request.max_steps == 3
    step = _end("hoap1", APPROACH, "n_step 1.00", chosen="side_step_left")
    assert robot.on_decision(step) == [], "a step is no end"
    ran_out = robot.on_decision(_end("hoap1", APPROACH, "no arrival in 3 steps"))
    [back_off] = [o for o in ran_out if isinstance(o, ModuleRequest)]
    assert back_off.module == "back_off" and back_off.max_steps == 0
    again = robot.on_decision(_end("hoap1", "back_off", "backed off"))
    assert _modules(again) == [APPROACH]


def test_each_commands_last_frame_is_acknowledged_with_the_newest_trial() -> None:
    """The selector decides a command's next primitive only once the behavior has weighed its
    last frame: every last frame of its own robot is answered, whatever the module."""
    robot = PassBehavior("hoap1", 120)
    last = frame(7, [blob("ball", (60, 100))])
    [seen] = robot.on_cues(last)
    assert isinstance(seen, BehaviorSeen) and (seen.command_seq, seen.trial) == (7, 0)
    robot.start()
    assert robot.on_cues(last)[-1] == seen.model_copy(update={"trial": 1})
    assert robot.on_cues(frame(7, [blob("ball", (60, 100))], last=False)) == []
    assert robot.on_cues(frame(7, [], robot="hoap2")) == []


def test_an_approach_that_fails_is_retried_then_given_up() -> None:
    robot = PassBehavior("hoap1", 120)
    robot.start()
    failed = _end("hoap1", APPROACH, "search: no primitive in the maps for this flow")
    assert [_modules(robot.on_decision(failed)) for _ in range(3)] == [[APPROACH]] * 3
    assert _modules(robot.on_decision(failed)) == [RECEIVE]


def test_a_missed_or_unreachable_ball_is_waited_for_again() -> None:
    robot = PassBehavior("hoap2", 120)
    robot.start()
    for reason in ("unreachable", "search: the ball never came"):
        assert _modules(robot.on_decision(_end("hoap2", RECEIVE, reason))) == [RECEIVE]


def test_a_ball_lying_still_near_a_receiver_is_fetched() -> None:
    robot = PassBehavior("hoap2", 120)
    robot.start()
    far = [
        frame(1, [blob("ball", (80.0, 30.0))], t / 10, last=False, robot="hoap2") for t in range(50)
    ]
    assert not any(robot.on_cues(c) for c in far), "a still ball far off is the partner's"
    near = [frame(1, [blob("ball", (80.0, 90.0))], 5 + t / 10, robot="hoap2") for t in range(40)]
    outs = [robot.on_cues(c) for c in near]
    fetched = [i for i, out in enumerate(outs) if _modules(out) == [APPROACH]]
    assert fetched and fetched[0] >= 30, "after 3 s lying still"


def test_a_receive_asked_again_keeps_the_still_balls_clock() -> None:
    """A trap that ends ``unreachable`` every second is asked again; the ball lying still by
    the receiver all that while is still fetched after 3 s."""
    robot = PassBehavior("hoap2", 120)
    robot.start()
    fetched = []
    for t in range(40):
        if t % 9 == 8:
            robot.on_decision(_end("hoap2", RECEIVE, "unreachable"))
        cue = frame(1, [blob("ball", (80.0, 90.0))], t / 10, last=False, robot="hoap2")
        fetched += [t] if _modules(robot.on_cues(cue)) == [APPROACH] else []
    assert fetched and fetched[0] == 30


def test_a_still_ball_is_fetched_when_nearer_than_the_partner_as_it_sees_it() -> None:
    """Partner's knees at row 40 of 120: ``mine_share`` of the way to the bottom is row 62."""
    knee = blob("knee", (60.0, 40.0))
    for ball_row, fetched in ((55.0, False), (70.0, True)):
        robot = PassBehavior("hoap2", 120)
        robot.start()
        seen = [
            frame(1, [blob("ball", (80.0, ball_row)), knee], t / 10, robot="hoap2")
            for t in range(40)
        ]
        outs = [_modules(robot.on_cues(c)) for c in seen]
        assert ([APPROACH] in outs) is fetched, ball_row


def test_a_silent_module_is_asked_for_again_as_a_new_trial() -> None:
    robot = PassBehavior("hoap1", 120)
    [_, first] = robot.start()
    assert robot.on_cues(frame(1, [], stamp_s=30.0, last=False)) == []
    [_, again] = robot.on_cues(frame(1, [], stamp_s=61.0, last=False))
    assert isinstance(first, ModuleRequest) and isinstance(again, ModuleRequest)
    assert again.module == APPROACH and again.trial > first.trial


def test_another_robots_messages_and_a_stopped_machine_do_nothing() -> None:
    robot = PassBehavior("hoap1", 120)
    robot.start()
    assert robot.on_decision(_end("hoap2", APPROACH, "arrived")) == []
    assert robot.on_cues(frame(1, [], stamp_s=100.0).model_copy(update={"robot": "hoap2"})) == []
    assert _modules(robot.stop()) == ["stop"] and robot.stop() == []
    assert robot.on_decision(_end("hoap1", APPROACH, "arrived")) == []
