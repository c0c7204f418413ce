"""The module vocabulary of the humanoids' selector: what a module is called, the closed set of
outcomes it ends with, the roles of the pass and the module sets that fill them.

One home for names that the selector (which runs the modules), the behavior (which asks for
them and moves on by their outcome), the experimenter and the report all use, so a module or
an outcome cannot exist in one of them and be missing in another.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import StrEnum


class Module(StrEnum):
    """Every module the selector runs (``ModuleRequest.module``); ``stop`` ends the running one."""

    approach = "approach"
    approach_random = "approach_random"
    approach_proportional = "approach_proportional"
    kick = "kick"
    kick_learn = "kick_learn"
    kick_zero = "kick_zero"
    kick_geometric = "kick_geometric"
    kick_partner = "kick_partner"
    kick_partner_geometric = "kick_partner_geometric"
    trap = "trap"
    trap_fixed_line = "trap_fixed_line"
    search = "search"
    search_partner = "search_partner"
    back_off = "back_off"
    stop = "stop"


class Outcome(StrEnum):
    """How a module ended (``SelectorDecision.outcome``); a decision that ends nothing has none."""

    arrived = "arrived"
    """The approach has the ball at the kicking position and the receiver ahead."""
    no_arrival = "no_arrival"
    """The approach ran out of its request's ``max_steps``."""
    no_candidate = "no_candidate"
    """The approach's maps offer no primitive for the flow it wants."""
    kicked = "kicked"
    """The kick went off and the robot watched the ball roll."""
    trapped = "trapped"
    """The trap ran and the ball lies still at the robot's feet."""
    unreachable = "unreachable"
    """The trap predictor sees the ball pass beyond the body's reach."""
    ball_never_came = "ball_never_came"
    """The trap waited its longest with the ball never coming (or never crossing the line)."""
    found = "found"
    """The search has its target in view."""
    not_found = "not_found"
    """The search turned its most without seeing its target."""
    backed_off = "backed_off"
    """The back-off took its back steps."""
    ball_lost = "ball_lost"
    """The ball is out of view."""
    partner_lost = "partner_lost"
    """The partner (its knees) is out of view."""
    pole_lost = "pole_lost"
    """The pole the kick aims at is out of view."""
    no_model = "no_model"
    """The module's learned model has not been announced yet."""
    no_primitive = "no_primitive"
    """The body has no primitive the module needs."""
    primitive_failed = "primitive_failed"
    """A primitive ended other than ``done`` (refused, timed out, fell)."""


def _ends(*outcomes: Outcome) -> frozenset[Outcome]:
    """A module's outcomes: these, or a primitive that failed."""
    return frozenset((*outcomes, Outcome.primitive_failed))


@dataclass(frozen=True)
class ModuleEntry:
    """One module: the row the report's timeline draws it on and the outcomes it ends with."""

    row: str
    outcomes: frozenset[Outcome]


_APPROACH = _ends(
    Outcome.arrived,
    Outcome.no_arrival,
    Outcome.no_candidate,
    Outcome.ball_lost,
    Outcome.partner_lost,
    Outcome.no_model,
)
_KICK_POLE = _ends(Outcome.kicked, Outcome.ball_lost, Outcome.pole_lost, Outcome.no_primitive)
_KICK_PARTNER = _ends(Outcome.kicked, Outcome.ball_lost, Outcome.partner_lost, Outcome.no_primitive)
_SEARCH = _ends(Outcome.found, Outcome.not_found)

#: The vocabulary: every module but ``stop``, with its timeline row and outcomes.
MODULES: dict[Module, ModuleEntry] = {
    Module.approach: ModuleEntry("approach", _APPROACH),
    Module.approach_random: ModuleEntry("approach", _APPROACH),
    Module.approach_proportional: ModuleEntry("approach", _APPROACH),
    Module.kick: ModuleEntry("kick", _KICK_POLE),
    Module.kick_learn: ModuleEntry("kick", _KICK_POLE),
    Module.kick_zero: ModuleEntry("kick", _KICK_POLE),
    Module.kick_geometric: ModuleEntry("kick", _KICK_POLE),
    Module.kick_partner: ModuleEntry("kick", _KICK_PARTNER),
    Module.kick_partner_geometric: ModuleEntry("kick", _KICK_PARTNER),
    Module.trap: ModuleEntry(
        "trap",
        _ends(
            Outcome.trapped,
            Outcome.ball_lost,
            Outcome.unreachable,
            Outcome.ball_never_came,
            Outcome.no_model,
        ),
    ),
    Module.trap_fixed_line: ModuleEntry(
        "trap", _ends(Outcome.trapped, Outcome.ball_lost, Outcome.ball_never_came)
    ),
    Module.search: ModuleEntry("search", _SEARCH),
    Module.search_partner: ModuleEntry("search", _SEARCH),
    Module.back_off: ModuleEntry("back off", _ends(Outcome.backed_off)),
}

STOPPED_ROW = "stopped"
"""The timeline's row for a robot with no module running."""


def timeline_rows() -> list[str]:
    """The report timeline's rows, bottom up: each module's row once, in vocabulary order."""
    return [*dict.fromkeys(entry.row for entry in MODULES.values()), STOPPED_ROW]


def timeline_row(module: str) -> str:
    """The row a behavior state's module is drawn on (``""``, or no module, is stopped)."""
    return next((entry.row for name, entry in MODULES.items() if name == module), STOPPED_ROW)


class Role(StrEnum):
    """What a module is for in the pass; the behavior's transitions are written over roles."""

    approach = "approach"
    kick = "kick"
    receive = "receive"
    search = "search"
    search_partner = "search_partner"
    back_off = "back_off"


class ModuleSet(StrEnum):
    """What plays the pass: the robots' learned modules, or hand-set ones with no learned map."""

    learned = "learned"
    hand_set = "hand_set"


_SEARCHES = {
    Role.search: Module.search,
    Role.search_partner: Module.search_partner,
    Role.back_off: Module.back_off,
}

#: The module that fills each role, per module set.
MODULE_SETS: dict[ModuleSet, dict[Role, Module]] = {
    ModuleSet.learned: {
        Role.approach: Module.approach,
        Role.kick: Module.kick_partner,
        Role.receive: Module.trap,
    }
    | _SEARCHES,
    ModuleSet.hand_set: {
        Role.approach: Module.approach_proportional,
        Role.kick: Module.kick_partner_geometric,
        Role.receive: Module.trap_fixed_line,
    }
    | _SEARCHES,
}
