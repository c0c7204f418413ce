"""The modules hold together: every module of the vocabulary has exactly one selector runner and
a row of its own in the report's timeline, and every outcome a role's module can end with has a
transition in the behavior's table (the way bit-bots test their decision tree against the
registered elements). The checker is shown to fail on a deliberately incomplete module."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

from schemas.modules import (
    MODULE_SETS,
    MODULES,
    STOPPED_ROW,
    Module,
    ModuleEntry,
    ModuleSet,
    Outcome,
    Role,
)
from services.behavior.transitions import TRANSITIONS, Then
from services.selector.runners import RUNNERS, runner_of
from services.selector.service import SelectorSettings


def problems(
    vocabulary: Mapping[Any, ModuleEntry],
    served: Mapping[str, Sequence[str]],
    module_sets: Mapping[Any, Mapping[Role, Any]],
    transitions: Mapping[tuple[Role, Outcome], Then],
) -> list[str]:
    """What is missing: ``served`` maps each runner to the modules it serves."""
    found = []
    for module, entry in vocabulary.items():
        runners = [name for name, modules in served.items() if module in modules]
        if len(runners) != 1:
            found.append(f"{module}: served by {len(runners)} runners {runners}")
        if not entry.row or entry.row == STOPPED_ROW:
            found.append(f"{module}: no row of its own in the timeline")
    for name, modules in served.items():
        found += [
            f"{name} serves {m}, not in the vocabulary" for m in modules if m not in vocabulary
        ]
    for set_name, roles in module_sets.items():
        for role, module in roles.items():
            if module not in vocabulary:
                found.append(f"{set_name}: {role} is {module}, not in the vocabulary")
                continue
            for outcome in sorted(vocabulary[module].outcomes):
                if (role, outcome) not in transitions:
                    found.append(
                        f"{set_name}: no transition for {role} ({module}) ending {outcome}"
                    )
    for (role, outcome), then in transitions.items():
        fillers = [roles[role] for roles in module_sets.values() if roles[role] in vocabulary]
        ends = {o for module in fillers for o in vocabulary[module].outcomes}
        if outcome not in ends:
            found.append(f"transition ({role}, {outcome}): no module in that role ends so")
        if then.role is None and role not in (Role.search, Role.search_partner, Role.back_off):
            found.append(f"transition ({role}, {outcome}) resumes, but {role} is no search")
    return found


def _served() -> dict[str, Sequence[str]]:
    return {runner.__name__: runner.modules for runner in RUNNERS}


def test_every_module_has_one_runner_a_row_and_a_transition_for_each_outcome() -> None:
    assert problems(MODULES, _served(), MODULE_SETS, TRANSITIONS) == []
    assert set(MODULES) == set(Module) - {Module.stop}, "every module but stop has an entry"


def test_an_incomplete_module_is_caught() -> None:
    """A ``dribble`` added to the vocabulary with no runner, no row, and an outcome whose
    transition is missing from its role: each is reported."""
    vocabulary: dict[Any, ModuleEntry] = {
        **MODULES,
        "dribble": ModuleEntry("", frozenset({Outcome.kicked})),
    }
    learned = MODULE_SETS[ModuleSet.learned]
    sets: dict[Any, Mapping[Role, Any]] = {
        **MODULE_SETS,
        "dribbling": {**learned, Role.receive: "dribble"},
    }
    found = problems(vocabulary, _served(), sets, TRANSITIONS)
    assert "dribble: served by 0 runners []" in found
    assert "dribble: no row of its own in the timeline" in found
    assert "dribbling: no transition for receive (dribble) ending kicked" in found


def test_each_runner_has_its_settings_section_and_one_codec_per_model() -> None:
    sections = [runner.section for runner in RUNNERS]
    assert len(set(sections)) == len(sections)
    fields = SelectorSettings.model_fields
    for runner in RUNNERS:
        assert fields[runner.section].annotation is runner.settings, runner.section
    codecs: dict[str, object] = {}
    for runner in RUNNERS:
        for name, codec in runner.follows.items():
            assert codecs.setdefault(name, codec) == codec, f"{name} read two ways"
    assert runner_of(Module.kick_partner).section == "kick"
