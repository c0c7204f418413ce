"""Who goes for a loose ball: exactly one owner from scripted costs (ties and silence included),
both robots judge the same owner whatever order their words arrive in, a frame waits for the
partner's word, and the behavior never goes for a ball its partner owns."""

from __future__ import annotations

import itertools
from collections import deque
from collections.abc import Callable

from schemas.learning import ModuleRequest, SelectorDecision, TeamMessage
from schemas.modules import MODULE_SETS, ModuleSet, Outcome, Role
from services.behavior.core import BehaviorConfig, Out, PassBehavior
from services.behavior.team import TeamTalk, Word, owner
from tests.learner.approach_fakes import blob, frame
from tests.selector.test_core import MATRICES, fake_maps

LEARNED = MODULE_SETS[ModuleSet.learned]
SWITCH = 2.0
"""Steps nearer by which a partner takes a ball a robot is going for."""


def _w(role: Role | None, cost: float | None) -> Word:
    """A word; a robot approaching goes for the ball."""
    return Word(0.0, role, cost, going=role == Role.approach)


def test_one_owner_from_two_costs_ties_to_the_first_kicker_and_silence_counts_as_none() -> None:
    receive = Role.receive
    assert owner({"a": _w(receive, 3.0), "b": _w(receive, 2.0)}, "a", SWITCH) == "b"
    assert owner({"a": _w(receive, 2.0), "b": _w(receive, 2.0)}, "b", SWITCH) == "b"
    assert owner({"a": _w(receive, 5.0), "b": _w(receive, None)}, "b", SWITCH) == "a", (
        "b sees no ball"
    )
    assert owner({"a": _w(receive, 5.0), "b": None}, "b", SWITCH) == "a", "b said nothing"
    assert owner({"a": _w(receive, None), "b": _w(Role.search, 1.0)}, "a", SWITCH) is None
    assert owner({"a": _w(Role.approach, None), "b": _w(receive, 0.5)}, "b", SWITCH) == "a", (
        "a goes"
    )
    assert owner({"a": _w(Role.kick, 4.0), "b": _w(Role.approach, 1.0)}, "a", SWITCH) == "b"
    backing_off = Word(0.0, Role.back_off, None, going=True)
    assert owner({"a": backing_off, "b": _w(receive, 0.5)}, "b", SWITCH) == "a", "a keeps it"


def test_a_ball_goes_to_a_partner_that_sees_it_much_nearer() -> None:
    """A robot going for a ball keeps it against a partner a step or two nearer, not against
    one more than ``switch_steps`` nearer (a trap that left the ball by the receiver's feet)."""
    going, receive = Role.approach, Role.receive
    assert owner({"a": _w(going, 6.9), "b": _w(receive, 3.3)}, "a", SWITCH) == "b"
    assert owner({"a": _w(going, 4.9), "b": _w(receive, 3.3)}, "a", SWITCH) == "a"
    assert owner({"a": _w(going, 6.9), "b": _w(receive, None)}, "a", SWITCH) == "a"
    assert owner({"a": _w(going, 6.9), "b": _w(Role.search, 1.0)}, "b", SWITCH) == "a"
    assert owner({"a": _w(going, 9.0), "b": _w(going, 3.0)}, "a", SWITCH) == "b"


def _message(robot: str, stamp_s: float, cost: float | None) -> TeamMessage:
    return TeamMessage(robot=robot, stamp_s=stamp_s, role=Role.receive, ball_cost_steps=cost)


def test_both_sides_judge_the_same_owner_whatever_arrives_when() -> None:
    """Two robots' costs cross over time; each hears the other's words late, by a different
    number of ticks, and holds its own frames until it may weigh them (as the service does);
    at every slot both judge the same owner."""
    times = [round(0.1 * i, 1) for i in range(1, 60)]
    cost = {"a": lambda t: 2.0 + 0.4 * t, "b": lambda t: 4.0 - 0.4 * t}  # cross at 2.5 s
    pair = {"a": "b", "b": "a"}
    for delays in ({"a": a, "b": b} for a, b in itertools.product((0, 2, 7), (0, 3, 5))):
        talks = {me: TeamTalk(me, other, 0.5, 0.25, SWITCH) for me, other in pair.items()}
        held: dict[str, deque[float]] = {"a": deque(), "b": deque()}
        coming: dict[str, deque[tuple[int, TeamMessage]]] = {"a": deque(), "b": deque()}
        judged: dict[str, dict[int, str | None]] = {"a": {}, "b": {}}
        for tick in range(len(times) + 20):
            for me, other in pair.items():
                held[me].extend(times[tick : tick + 1])
                while coming[me] and coming[me][0][0] <= tick:
                    talks[me].said(coming[me].popleft()[1])
                while held[me] and talks[me].ready(held[me][0]):
                    t = held[me].popleft()
                    slot = talks[me].due(t)
                    if slot is not None:
                        judged[me][slot] = talks[me].judge(t, "a")
                    said = _message(me, t, cost[me](t))
                    talks[me].said(said)
                    coming[other].append((tick + delays[other], said))
        assert judged["a"] == judged["b"] and len(judged["a"]) > 8, delays
        assert set(judged["a"].values()) - {None} == {"a", "b"}, "the owner changes"


def test_a_frame_waits_for_a_word_of_the_partner_past_the_slot() -> None:
    talk = TeamTalk("a", "b", 0.5, 0.25, SWITCH)
    assert talk.due(0.2) is None and talk.ready(0.2), "no slot is due before 0.25 s"
    assert not talk.ready(0.8), "slot 1 (0.5 s) is due at 0.75 s: no word heard yet"
    talk.said(_message("b", 0.0, None))
    assert not talk.ready(0.8), "the partner's word at 0.0 is not past slot 1 (0.5 s)"
    talk.said(_message("b", 0.6, None))
    assert talk.ready(0.8)
    talk.deaf = True
    assert talk.ready(2.0), "a silent partner: judged alone"
    talk.said(_message("b", 1.0, None))
    assert not talk.deaf, "it speaks again"


def _receiving(
    partner: Callable[[float], TeamMessage], seconds: float = 6.0
) -> tuple[PassBehavior, list[Out], dict[float, tuple[Role | None, str | None]]]:
    """hoap2 receiving with a ball lying still in view, its partner telling ``partner(t)`` on
    every frame just before hoap2's own; its outputs, and its role and owner after each frame."""
    robot = PassBehavior("hoap2", 120, BehaviorConfig(partner="hoap1"))
    robot.set_maps(fake_maps(MATRICES))
    robot.start()
    outs: list[Out] = []
    after: dict[float, tuple[Role | None, str | None]] = {}
    for t in range(1, round(seconds * 10)):
        stamp = t / 10
        robot.on_team(partner(stamp))
        cues = frame(1, [blob("ball", (80.0, 90.0))], stamp, last=False, robot="hoap2")
        assert robot.ready(cues)
        outs += robot.on_cues(cues)
        after[stamp] = (robot.role, robot.owner)
    return robot, outs, after


def _receiver(partner_cost: float | None) -> tuple[PassBehavior, list[Out]]:
    """:func:`_receiving` for 6 s with the partner receiving too, telling ``partner_cost``."""

    def word(stamp: float) -> TeamMessage:
        return TeamMessage(
            robot="hoap1", stamp_s=stamp, role=Role.receive, ball_cost_steps=partner_cost
        )

    robot, outs, _ = _receiving(word)
    return robot, outs


def test_a_still_ball_is_fetched_by_the_robot_it_costs_less() -> None:
    _, outs = _receiver(partner_cost=None)
    asked = [o for o in outs if isinstance(o, ModuleRequest)]
    assert [a.module for a in asked] == [LEARNED[Role.approach]], "the partner sees no ball"
    told = [o for o in outs if isinstance(o, TeamMessage) and o.ball_cost_steps is not None]
    assert told and told[0].stamp_s >= 3.1, "its cost is said once the ball lay still 3 s"


def test_a_ball_the_partner_reaches_cheaper_is_left_to_it() -> None:
    robot, outs = _receiver(partner_cost=0.0)
    assert not [o for o in outs if isinstance(o, ModuleRequest)]
    assert robot.role == Role.receive


def test_a_ball_handed_over_is_taken_only_once_the_partner_has_turned_back() -> None:
    """hoap1 goes for the ball from far off until 5 s; hoap2 sees it lie still much nearer and
    owns it, but goes only at the first slot whose word of hoap1's no longer says it goes: the
    two are never both at the ball."""

    def word(stamp: float) -> TeamMessage:
        going = stamp < 5.0
        role = Role.approach if going else Role.receive
        return TeamMessage(
            robot="hoap1", stamp_s=stamp, role=role, going=going, ball_cost_steps=50.0
        )

    _, outs, after = _receiving(word, seconds=8.0)
    assert all(role == Role.receive for t, (role, _) in after.items() if t < 5.0)
    assert after[4.0] == (Role.receive, "hoap2"), "it owns the ball, still receiving"
    went = [t for t, (role, _) in after.items() if role == Role.approach]
    assert went and 5.0 < went[0] <= 5.8, went
    assert len([o for o in outs if isinstance(o, ModuleRequest)]) == 1


def test_a_robot_going_for_a_ball_its_partner_goes_for_too_turns_back_unless_first() -> None:
    for first, turns_back in (("hoap1", True), ("hoap2", False)):
        robot = PassBehavior("hoap2", 120, BehaviorConfig(partner="hoap1", first_kicker=first))
        robot.start()  # hoap2 receives; the ball is trapped: it goes for it
        robot.role = Role.approach
        robot.module = LEARNED[Role.approach]
        asked = []
        for t in range(1, 12):
            robot.on_team(
                TeamMessage(robot="hoap1", stamp_s=t / 10, role=Role.approach, going=True)
            )
            cues = frame(1, [], t / 10, last=False, robot="hoap2")
            asked += [o.module for o in robot.on_cues(cues) if isinstance(o, ModuleRequest)]
        assert (asked == [LEARNED[Role.receive]]) is turns_back, first


def test_a_ball_the_partner_goes_for_is_left_to_it_after_a_trap_or_a_search() -> None:
    """While hoap1 goes for the ball, hoap2's trap or found ball leads it to receive; once
    nobody claims the ball, a trap leads it to approach again."""
    robot = PassBehavior("hoap2", 120, BehaviorConfig(partner="hoap1"))
    robot.start()
    for t in range(1, 12):
        robot.on_team(TeamMessage(robot="hoap1", stamp_s=t / 10, role=Role.approach, going=True))
        robot.on_cues(frame(1, [], t / 10, last=False, robot="hoap2"))
    assert robot.owner == "hoap1"
    trapped = robot.on_decision(_decision("hoap2", LEARNED[Role.receive], Outcome.trapped))
    assert [o.module for o in trapped if isinstance(o, ModuleRequest)] == [LEARNED[Role.receive]]
    robot.resume = Role.approach  # a search that resumes an approach
    robot.role, robot.module = Role.search, "search"
    found = robot.on_decision(_decision("hoap2", "search", Outcome.found))
    assert [o.module for o in found if isinstance(o, ModuleRequest)] == [LEARNED[Role.receive]]
    robot.owner = None
    trapped = robot.on_decision(_decision("hoap2", LEARNED[Role.receive], Outcome.trapped))
    assert [o.module for o in trapped if isinstance(o, ModuleRequest)] == [LEARNED[Role.approach]]


def _decision(robot: str, module: str, outcome: Outcome) -> SelectorDecision:
    return SelectorDecision(robot=robot, module=module, outcome=outcome)


def test_a_robot_backing_off_from_its_ball_keeps_it() -> None:
    """hoap1's approach ran out of steps and backs off: it still goes for the ball, so a
    partner that sees the ball lying still, even cheaper, leaves it."""
    robot = PassBehavior("hoap1", 120, BehaviorConfig(partner="hoap2"))
    robot.start()
    robot.on_decision(_decision("hoap1", LEARNED[Role.approach], Outcome.no_arrival))
    assert robot.role == Role.back_off and robot.going
    said = []
    for t in range(1, 12):
        word = TeamMessage(robot="hoap2", stamp_s=t / 10, role=Role.receive, ball_cost_steps=0.0)
        robot.on_team(word)
        said += robot.on_cues(frame(1, [], t / 10, last=False))
    assert robot.owner == "hoap1" and robot.role == Role.back_off
    assert all(o.going for o in said if isinstance(o, TeamMessage))


def test_a_kicker_keeps_its_ball_while_it_kicks() -> None:
    """hoap1 arrived and kicks; its own still clock starts again with the kick, but a partner
    that has seen the ball lie still all along, however cheap, does not take it."""
    robot = PassBehavior("hoap1", 120, BehaviorConfig(partner="hoap2"))
    robot.start()
    robot.on_decision(_decision("hoap1", LEARNED[Role.approach], Outcome.arrived))
    assert robot.role == Role.kick and robot.going
    for t in range(1, 12):
        word = TeamMessage(robot="hoap2", stamp_s=t / 10, role=Role.receive, ball_cost_steps=0.0)
        robot.on_team(word)
        robot.on_cues(frame(1, [], t / 10, last=False))
    assert robot.owner == "hoap1" and robot.role == Role.kick
