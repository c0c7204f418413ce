"""Stage 4: when an obstacle is in the way, which action gets it out, and the mode switch."""

from __future__ import annotations

import numpy as np

from services.models.motion_basis import fit_basis
from services.perception.percepts import Percept
from services.qlearner.coordination import (
    CoordinationConfig,
    Coordinator,
    Search,
    avoiding_action,
    forward_action,
    in_the_way,
    turn_rates,
)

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


def test_avoidance_does_not_reverse_out_of_the_way_it_cannot_see() -> None:
    """Backing while turning moves the obstacle outwards faster and up the image, but drives
    the robot's rear at whatever is behind it: only a touch backs off."""
    back_left = 10 * SIDE - 1.5 * DOWN
    flows = np.concatenate([FLOWS, back_left[None]])
    right = _block(range(2, 5), range(3, 5))
    uncapped = CoordinationConfig(outward_cap_px=12.0)
    assert avoiding_action(flows, right, uncapped) == 4  # the spin, not the reversing turn (5)
    touching = _block(range(0, 7), range(0, 7), touching=True)
    assert avoiding_action(flows, touching, CONFIG) in (1, 5)  # both move it up: back off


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


def test_turn_rates_read_the_sideways_flow_of_the_centre_column() -> None:
    np.testing.assert_allclose(turn_rates(FLOWS, 7), [4.0, 0.0, 0.0, -4.0, 8.0])


def test_the_remembered_target_is_turned_to_then_gone_round_when_hidden() -> None:
    """Focal 100 px, 160 px wide: the view spans ±0.67 rad, its inner half ±0.34."""
    config = CoordinationConfig(hidden_after=2, detour_away_rad=0.7, detour_actions=2)
    coordinator = Coordinator(FLOWS, 7, forward=2, config=config, focal_px=100.0, width_px=160)
    pursue = 0
    assert coordinator.decide(Percept(0.8, 0.1), None, pursue, None) == (pursue, "pursue")
    assert abs(coordinator.memory.bearing - np.arctan(0.48)) < 1e-9
    # A left turn (two frame pairs) moves the image 8 px right: the target is now 0.53 rad
    # right, out of the inner half: turn right towards it, 0.08 rad a turn.
    action, mode = coordinator.decide(None, None, pursue, last=0, frames=2.0)
    assert (ACTIONS[action], mode) == ("right", "search")
    assert abs(coordinator.memory.bearing - np.arctan(0.48) - 0.08) < 1e-9
    names = []
    for _ in range(9):
        action, mode = coordinator.decide(None, None, pursue, last=action, frames=2.0)
        assert mode == "search"
        names.append(ACTIONS[action])
        if names[-1] == "spin_left":
            assert coordinator.detour is not None and coordinator.detour.side == 1.0
    # 0.45, 0.37 rad: turning; 0.29: in view yet unseen for long: hidden, so it goes round,
    # keeping it on the right (0.45, 0.61, 0.77 > 0.7), drives twice, then turns back to it.
    assert names == ["right", "right"] + ["spin_left"] * 3 + ["forward"] * 2 + ["right"] * 2
    assert coordinator.detour is None
    # Seen again, pursuit has it; no bearing at all (no focal length): the old search.
    assert coordinator.decide(Percept(0.5, 0.1), None, pursue, last=3)[1] == "pursue"
    blind = Coordinator(FLOWS, 7, forward=2, config=config)
    blind.decide(Percept(0.8, 0.1), None, pursue)
    assert blind.decide(None, None, pursue, last=0, frames=2.0) == (pursue, "pursue")
    assert blind.memory.bearing is None


def test_avoidance_would_rather_spin_than_swing_the_body_round_on_one_wheel() -> None:
    """A pivot driving the near floor ahead moves a far obstacle out a little faster than a
    turn on the spot; its drive costs more than that."""
    bottom = (CENTERS[:, 1] > 70)[:, None] * np.tile([0.0, 2.0], (49, 1))
    flows = np.stack([3 * SIDE, 3.5 * SIDE + bottom])
    high = _block(range(1, 3), range(3, 5))
    assert avoiding_action(flows, high, CoordinationConfig(drive_weight=0.0)) == 1
    assert avoiding_action(flows, high, CoordinationConfig(drive_weight=1.0)) == 0


def test_avoidance_never_stands_still_in_front_of_an_obstacle() -> None:
    """Every turn that moves it out also brings it nearer (scores below zero): standing still
    scored best, and the obstacle stayed in the way for good."""
    still = 0.05 * SIDE  # a learned stand-still: near zero, not zero
    turn_in = 3 * SIDE + 2 * DOWN  # moves it out, but down the image faster
    flows = np.stack([still, turn_in, -3 * SIDE + 2 * DOWN])
    right = _block(range(2, 5), range(3, 5))
    assert avoiding_action(flows, right, CONFIG) == 1


def test_a_far_target_straight_ahead_is_driven_at_not_left_to_the_table() -> None:
    """Pursuit's far states are its least learned; a near or off-centre target is its own."""
    coordinator = Coordinator(FLOWS, 7, forward=2, config=CONFIG)
    pursue = 0
    assert coordinator.decide(Percept(0.55, 0.06), None, pursue) == (2, "pursue")
    assert coordinator.decide(Percept(0.75, 0.06), None, pursue) == (pursue, "pursue")
    assert coordinator.decide(Percept(0.5, 0.2), None, pursue) == (pursue, "pursue")


def test_an_avoidance_turns_on_after_the_obstacle_leaves_the_way() -> None:
    """It leaves the windows while still close beside the path: the turn goes on for three
    more decisions (four out of the way) before the pass."""
    config = CoordinationConfig(pass_actions=1)
    coordinator = Coordinator(FLOWS, 7, forward=2, config=config)
    target, pursue = Percept(0.3, 0.2), 0
    ahead = _block(range(1, 4), range(3, 5))
    modes = [coordinator.decide(target, ahead, pursue)[1]]
    modes += [coordinator.decide(target, None, pursue)[1] for _ in range(5)]
    assert modes == ["avoid"] * 4 + ["pass", "pursue"]
