"""Who goes for a loose ball: the two behaviors' team talk (the one message a brain reads of
its partner, contract 1), decided the same way on both sides.

Each behavior says, on every frame it weighs (:class:`schemas.learning.TeamMessage`), its role
and its own cost to reach a ball lying still in its view (steps of its own maps). Ownership is
judged on a grid of sim times (``slot_s``): for slot k both robots take each side's last word
at or before k·slot_s, so both compute the same owner from the same two words. A robot judges
slot k at its first frame ``lag_s`` past it, once its partner has said anything later than
k·slot_s (then every earlier word of it has come: one publisher, one key, in order). The
partner has a frame within ``lag_s`` of any sim time the sim passes, so the wait never waits on
the robot itself; the service gives up on a silent partner after a wall-time limit (the one
way timing can change a run: a partner that stopped talking).
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass

from schemas.learning import TeamMessage
from schemas.modules import Role

CLAIMING = (Role.receive, Role.kick)
"""A robot in these roles claims a ball it sees lying still (a kicker watches its kick roll)."""


@dataclass(frozen=True)
class Word:
    """What one robot said of itself at one sim time."""

    stamp_s: float
    role: Role | None
    cost_steps: float | None
    going: bool = False


def word(message: TeamMessage) -> Word:
    return Word(message.stamp_s, message.role, message.ball_cost_steps, message.going)


def owner(words: dict[str, Word | None], first: str, switch_steps: float) -> str | None:
    """The robot that goes: one already going beats one that only sees a still ball, unless
    it sees the ball too and the other's cost is lower by more than ``switch_steps`` (a
    receiver whose trap left the ball by its feet sees it lie still a second after a far
    partner did); among equals the lower cost (none: infinite), ties to ``first``; None when
    nobody claims. A robot going for a ball says its cost to the ball wherever it sees it, one
    that claims says it only once the ball has lain still in its view."""

    def cost(said: Word) -> float:
        return math.inf if said.cost_steps is None else said.cost_steps

    def rank(item: tuple[str, Word]) -> tuple[int, float, int]:
        name, said = item
        return (0 if said.going else 1, cost(said), 0 if name == first else 1)

    claims = [
        (name, said)
        for name, said in words.items()
        if said is not None
        and (said.going or (said.role in CLAIMING and said.cost_steps is not None))
    ]
    if not claims:
        return None
    keeper = min(claims, key=rank)
    cheapest = min(claims, key=lambda item: (cost(item[1]), rank(item)))
    if cost(cheapest[1]) + switch_steps < cost(keeper[1]) < math.inf:
        return cheapest[0]
    return keeper[0]


class TeamTalk:
    """One robot's side of the talk: its own words, its partner's, and the slots judged."""

    def __init__(
        self, robot: str, partner: str, slot_s: float, lag_s: float, switch_steps: float
    ) -> None:
        self.robot, self.partner = robot, partner
        self.slot_s, self.lag_s, self.switch_steps = slot_s, lag_s, switch_steps
        self.own: deque[Word] = deque()
        self.heard: deque[Word] = deque()
        self.judged = -1
        """The last slot judged."""
        self.deaf = False
        """The partner went silent: slots are judged on this robot's word alone."""
        self.partner_going = False
        """Whether the partner's word at the last slot judged said it goes for the ball."""

    def said(self, message: TeamMessage) -> None:
        """A word of this robot (published) or of its partner (heard); others are ignored."""
        if message.robot == self.robot:
            self.own.append(word(message))
            at_s = self._slot(message.stamp_s) * self.slot_s + 1e-9
            for words in (self.own, self.heard):  # no slot before this frame's is judged again
                _last(words, at_s)
        elif message.robot == self.partner:
            self.heard.append(word(message))
            self.deaf = False

    def _slot(self, stamp_s: float) -> int:
        """The last slot a frame at ``stamp_s`` is ``lag_s`` past."""
        return math.floor((stamp_s - self.lag_s) / self.slot_s + 1e-9)

    def due(self, stamp_s: float) -> int | None:
        """The slot to judge at a frame of this robot at ``stamp_s``, if one is due."""
        slot = self._slot(stamp_s)
        return slot if slot > self.judged and slot >= 0 else None

    def ready(self, stamp_s: float) -> bool:
        """Whether a frame at ``stamp_s`` can be weighed: no slot due, or the partner has said
        something later than it (or is taken as silent)."""
        slot = self.due(stamp_s)
        if slot is None or self.deaf:
            return True
        return bool(self.heard) and self.heard[-1].stamp_s > slot * self.slot_s + 1e-9

    def judge(self, stamp_s: float, first: str) -> str | None:
        """The owner at the slot due at ``stamp_s`` (call when :meth:`ready`); None: nobody."""
        slot = self.due(stamp_s)
        assert slot is not None
        self.judged = slot
        at_s = slot * self.slot_s + 1e-9
        words = {self.robot: _last(self.own, at_s), self.partner: _last(self.heard, at_s)}
        heard = words[self.partner]
        self.partner_going = heard is not None and heard.going
        return owner(words, first, self.switch_steps)


def _last(words: deque[Word], at_s: float) -> Word | None:
    """The last word at or before ``at_s``; older ones are dropped (the slots judged only move
    on, so the memory stays bounded while nothing is judged too)."""
    while len(words) > 1 and words[1].stamp_s <= at_s:
        words.popleft()
    return words[0] if words and words[0].stamp_s <= at_s else None
