"""Stage 4: when an obstacle is in the way, which action gets it out, and the mode switch."""

from __future__ import annotations

import numpy as np

from services.learner.motion_basis import fit_basis
from services.qlearner.coordination import (
    CoordinationConfig,
    Coordinator,
    Search,
    avoiding_action,
    forward_action,
    in_the_way,
)
from services.qlearner.core import Percept

XS, YS = np.meshgrid(np.linspace(12, 148, 7), np.linspace(12, 108, 7))
CENTERS = np.stack([XS.ravel(), YS.ravel()], axis=1)
ACTIONS = ["left", "back", "forward", "right", "spin_left"]
DOWN = np.tile([0.0, 1.0], (49, 1)) * (1 + CENTERS[:, 1:] / 100)
SIDE = np.tile([1.0, 0.0], (49, 1))
#: A left turn moves the image right, driving forward moves the floor down the image.
FLOWS = np.stack([4 * SIDE, -1.5 * DOWN, 1.5 * DOWN, -4 * SIDE, 8 * SIDE])
CONFIG = CoordinationConfig()


def _block(rows: range, cols: range, touching: bool = False) -> Percept:
    cells = frozenset(r * 7 + c for r in rows for c in cols)
    x = (np.mean(list(cols)) + 0.5) / 7
    return Percept(x, len(cells) / 49, touching, cells)


def test_search_turns_then_drives_then_turns_again() -> None:
    search = Search(turn_actions=3, drive_actions=2)
    steps = [search.step(False) for _ in range(7)]
    assert steps == ["turn", "turn", "turn", "drive", "drive", "turn", "turn"]
    assert search.step(True) == "pursue"
    assert search.step(False) == "turn"


def test_forward_is_the_action_that_moves_the_floor_down_the_image() -> None:
    actions = ACTIONS[:4]
    basis = fit_basis(actions, FLOWS[:4], CENTERS)
    expected = np.array([basis.expected_flow_px(a) for a in actions])
    assert actions[forward_action(expected)] == "forward"


def test_an_obstacle_is_in_the_way_across_the_path_not_beside_it() -> None:
    config = CoordinationConfig(widen=0.5)
    assert in_the_way(_block(range(1, 4), range(2, 4)), 7, config)
    # Two columns wide at the right edge: the path (half a width either side) misses it …
    assert not in_the_way(_block(range(1, 4), range(5, 7)), 7, config)
    # … but not a path twice as wide, nor the same obstacle one column nearer the centre.
    assert in_the_way(_block(range(1, 4), range(5, 7)), 7, CoordinationConfig(widen=1.0))
    assert in_the_way(_block(range(1, 4), range(4, 6)), 7, config)
    # Tiny groups are too far (or too doubtful) to matter.
    assert not in_the_way(_block(range(2, 3), range(3, 4)), 7, config)
    assert not in_the_way(None, 7, config)


def test_avoidance_turns_away_from_the_obstacle_side_and_backs_off_at_contact() -> None:
    right = _block(range(2, 5), range(3, 5))  # a little right of centre
    left = _block(range(2, 5), range(2, 4))
    # Away from the right means moving its windows further right: a left turn, the slow one
    # (the spin moves them as far out within the cap, and faster).
    assert ACTIONS[avoiding_action(FLOWS, right, CONFIG)] == "left"
    assert ACTIONS[avoiding_action(FLOWS, left, CONFIG)] == "right"
    assert ACTIONS[avoiding_action(FLOWS, left, CONFIG, side=1.0)] == "left"  # a side kept
    touching = _block(range(0, 7), range(0, 7), touching=True)
    assert ACTIONS[avoiding_action(FLOWS, touching, CONFIG)] == "back"


def test_the_coordinator_avoids_then_passes_then_pursues() -> None:
    config = CoordinationConfig(pass_actions=2, clear_decisions=2)
    coordinator = Coordinator(FLOWS, 7, forward=2, config=config)
    target, pursue = Percept(0.5, 0.1), 0
    ahead = _block(range(1, 4), range(3, 5))  # right of centre: pushed further right
    left_of_centre = _block(range(1, 4), range(2, 4))
    decided = [coordinator.decide(target, ahead, pursue)]
    decided.append(coordinator.decide(target, left_of_centre, pursue))  # it keeps its side
    decided += [coordinator.decide(target, None, pursue) for _ in range(4)]
    assert [mode for _, mode in decided] == ["avoid", "avoid", "avoid", "pass", "pass", "pursue"]
    assert {ACTIONS[action] for action, _ in decided[:3]} == {"left"}
    # Pinned (the view stands out whatever it does), it backs off only so many times, then
    # drives ahead as many, then backs off again.
    coordinator.reset()
    full = _block(range(0, 7), range(0, 7), touching=True)
    pinned = [ACTIONS[coordinator.decide(target, full, pursue)[0]] for _ in range(7)]
    assert pinned == ["back"] * 3 + ["forward"] * 3 + ["back"]
    # A target about to be touched is not given up for an obstacle.
    near = Percept(0.5, 0.6, touching=True)
    assert coordinator.decide(near, ahead, pursue) == (pursue, "pursue")
    # With the target out of view, the search drives ahead between its turns.
    coordinator.reset()
    lost = [coordinator.decide(None, None, pursue)[1] for _ in range(22)]
    assert lost[:16] == ["pursue"] * 16 and lost[16:] == ["search"] * 6
