"""The search module: a look, a back step, then turns towards where the ball was last seen,
until the ball is in view or the turns run out."""

from __future__ import annotations

import numpy as np

from schemas.commands import PrimitiveCommand, PrimitiveStatus
from schemas.learning import ModuleRequest, SelectorDecision
from services.perception.cues import OwnBody
from services.selector.module import Out
from services.selector.search import SearchConfig, SearchSelector
from tests.learner.approach_fakes import blob, description, frame


def _after(
    search: SearchSelector,
    command: Out,
    ball: tuple[float, float] | None,
    knee: tuple[float, float] | None = None,
) -> list[Out]:
    """``command`` ends with a frame that shows the ball or a knee (or not): what the search
    does next."""
    assert isinstance(command, PrimitiveCommand)
    blobs = [blob(label, at) for label, at in (("ball", ball), ("knee", knee)) if at]
    search.on_cues(frame(command.seq, blobs))
    status = PrimitiveStatus(
        robot="hoap1", command_seq=command.seq, primitive=command.primitive, state="done"
    )
    return search.on_status(status)


def test_the_search_steps_back_then_turns_to_the_last_side_and_finds_the_ball() -> None:
    search = SearchSelector(description(), SearchConfig(max_turns=3))
    search.seen(frame(1, [blob("ball", (150.0, 100.0))]))  # last seen on the right
    [look] = search.on_request(ModuleRequest(robot="hoap1", module="search", trial=1))
    [back] = _after(search, look, None)
    [turn] = _after(search, back, None)
    assert isinstance(back, PrimitiveCommand) and back.primitive == "back_step_right"
    assert isinstance(turn, PrimitiveCommand) and turn.primitive == "curve_walk_right"
    assert turn.params == {"stride": 0.0, "turn": 1.0}
    [found] = _after(search, turn, (80.0, 60.0))
    assert isinstance(found, SelectorDecision) and found.reason == "found"
    assert search.module is None


def test_the_search_gives_up_after_its_turns() -> None:
    search = SearchSelector(description(), SearchConfig(max_turns=2))
    [command] = search.on_request(ModuleRequest(robot="hoap1", module="search", trial=1))
    moves = []
    while isinstance(command, PrimitiveCommand):
        [command] = _after(search, command, None)
        moves.append(getattr(command, "primitive", ""))
    assert moves[:3] == ["back_step_left", "curve_walk_left", "curve_walk_left"]
    assert isinstance(command, SelectorDecision) and command.reason == "search: not found"


def test_the_partner_search_turns_at_once_and_ignores_the_robots_own_knees() -> None:
    search = SearchSelector(description())
    search.own = OwnBody(np.array([[40.0, 100.0]]))
    [look] = search.on_request(ModuleRequest(robot="hoap1", module="search_partner", trial=1))
    [turn] = _after(search, look, None, knee=(40.0, 100.0))  # its own knee: not the partner
    assert isinstance(turn, PrimitiveCommand) and turn.primitive == "curve_walk_left"
    [found] = _after(search, turn, None, knee=(90.0, 40.0))
    assert isinstance(found, SelectorDecision) and found.reason == "found"


def test_a_back_off_takes_its_back_steps_even_with_the_ball_in_view() -> None:
    search = SearchSelector(description(), SearchConfig(back_off_steps=2))
    [command] = search.on_request(ModuleRequest(robot="hoap1", module="back_off", trial=1))
    moves = []
    while isinstance(command, PrimitiveCommand):
        [command] = _after(search, command, (80.0, 100.0))
        moves.append(getattr(command, "primitive", ""))
    assert moves == ["back_step_left", "back_step_left", ""]
    assert isinstance(command, SelectorDecision) and command.reason == "backed off"


def test_another_module_stops_the_search() -> None:
    search = SearchSelector(description())
    search.on_request(ModuleRequest(robot="hoap1", module="search", trial=1))
    assert search.on_request(ModuleRequest(robot="hoap1", module="trap", trial=2)) == []
    assert search.module is None
