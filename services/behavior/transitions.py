"""The pass's state machine as a table: (the role that ended, its outcome) → what comes next.

A role's module ends with one of its closed set of outcomes (:mod:`schemas.modules`); the
behavior looks the pair up here and asks for the next role's module. ``why`` is the behavior's
logged reason, formatted with the ended ``module`` and the selector's ``reason``.
"""

from __future__ import annotations

from typing import NamedTuple

from schemas.modules import Outcome, Role


class Then(NamedTuple):
    """What follows an ended module.

    ``role``: the next role, or ``None`` for the role a search resumes. ``resume``: for a
    search or back-off, the role it resumes when it ends well. ``retry``: the next role is
    asked at most ``BehaviorConfig.retries`` times in a row, then ``retry`` follows instead.
    ``settle``: the retry count starts again (the role did its job)."""

    role: Role | None
    why: str
    resume: Role | None = None
    retry: Then | None = None
    settle: bool = False


RESUME = None
"""``Then.role`` for the role a search or back-off resumes."""
_LOST = "{module}: the ball is out of view"
_APPROACH_AGAIN = Then(
    Role.approach, "again ({reason})", retry=Then(Role.receive, "gave up ({reason})", settle=True)
)
_KICK_STOPPED = "kick stopped ({reason})"
_RECEIVE_AGAIN = Then(Role.receive, "again ({reason})")
_GAVE_UP = Then(Role.receive, "gave up ({reason})")
_RESUMED = Then(RESUME, "then again ({reason})")

#: The pass: every outcome of every role's modules, and what follows it.
TRANSITIONS: dict[tuple[Role, Outcome], Then] = {
    (Role.approach, Outcome.arrived): Then(Role.kick, "in position", settle=True),
    (Role.approach, Outcome.ball_lost): Then(Role.search, _LOST, resume=Role.approach),
    (Role.approach, Outcome.no_arrival): Then(Role.back_off, "{reason}", resume=Role.approach),
    (Role.approach, Outcome.partner_lost): Then(
        Role.search_partner, "{module}: the partner is out of view", resume=Role.approach
    ),
    (Role.approach, Outcome.no_candidate): _APPROACH_AGAIN,
    (Role.approach, Outcome.no_model): _APPROACH_AGAIN,
    (Role.approach, Outcome.primitive_failed): _APPROACH_AGAIN,
    (Role.kick, Outcome.kicked): Then(
        Role.receive, "kicked: the partner has the ball", settle=True
    ),
    (Role.kick, Outcome.ball_lost): Then(Role.search, _KICK_STOPPED, resume=Role.approach),
    (Role.kick, Outcome.partner_lost): Then(
        Role.search_partner, _KICK_STOPPED, resume=Role.approach
    ),
    (Role.kick, Outcome.no_primitive): Then(Role.approach, _KICK_STOPPED),
    (Role.kick, Outcome.primitive_failed): Then(Role.approach, _KICK_STOPPED),
    (Role.receive, Outcome.trapped): Then(Role.approach, "trapped: the ball is mine"),
    (Role.receive, Outcome.ball_lost): Then(Role.search, _LOST, resume=Role.receive),
    (Role.receive, Outcome.unreachable): _RECEIVE_AGAIN,
    (Role.receive, Outcome.ball_never_came): _RECEIVE_AGAIN,
    (Role.receive, Outcome.no_model): _RECEIVE_AGAIN,
    (Role.receive, Outcome.primitive_failed): _RECEIVE_AGAIN,
    (Role.search, Outcome.found): Then(RESUME, "found the ball"),
    (Role.search, Outcome.not_found): _GAVE_UP,
    (Role.search, Outcome.primitive_failed): _GAVE_UP,
    (Role.search_partner, Outcome.found): Then(RESUME, "found the ball"),
    (Role.search_partner, Outcome.not_found): _GAVE_UP,
    (Role.search_partner, Outcome.primitive_failed): _GAVE_UP,
    (Role.back_off, Outcome.backed_off): _RESUMED,
    (Role.back_off, Outcome.primitive_failed): _RESUMED,
}
