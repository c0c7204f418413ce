"""The selector core on a fake model: eqs. 8–12, clamping, missing cues, arrival."""

from __future__ import annotations

import math

import numpy as np
import pytest
import torch
from torch import nn

from schemas.commands import PrimitiveCommand, PrimitiveStatus
from schemas.learning import ModuleRequest, SelectorDecision
from schemas.modules import Outcome
from services.models.approach_maps import SOM_SIDE, ApproachMaps
from services.models.kick_net import KickNet, KickSample
from services.models.names import KICK_MODEL, MAPS_MODEL
from services.selector.core import ApproachSelector, SelectorConfig, evaluate, parameter_grid
from tests.learner.approach_fakes import WALKS, cues, description

SCALE_PX = 4.0
TARGET_PX = (80.0, 100.0)


def linear_net(matrix: np.ndarray, offset: int) -> nn.Linear:
    """A net of the maps' shape computing (inputs[offset:offset+2]) @ matrix.T."""
    net = nn.Linear(4, 2)
    with torch.no_grad():
        net.weight.zero_()
        net.bias.zero_()
        net.weight[:, offset : offset + 2] = torch.as_tensor(matrix, dtype=torch.float32)
    return net


def fake_maps(matrices: dict[str, np.ndarray]) -> ApproachMaps:
    """Δr = M_i a px everywhere; g_p^i its exact inverse; every node proposes every primitive."""
    return ApproachMaps(
        primitives=list(WALKS),
        image_size_px=(160.0, 120.0),
        dr_scale_px=SCALE_PX,
        dr_max_px=10.0,
        forward={p: linear_net(m / SCALE_PX, 2) for p, m in matrices.items()},
        inverse={p: linear_net(np.linalg.inv(m) * SCALE_PX, 2) for p, m in matrices.items()},
        som_codebook=np.random.default_rng(0).normal(size=(SOM_SIDE, SOM_SIDE, 4)),
        m=np.isin(WALKS, list(matrices))[None, None, :].repeat(SOM_SIDE, 0).repeat(SOM_SIDE, 1),
        kick_targets_px=np.array([TARGET_PX]),
    )


#: forward_walk_left brings the ball down the image (closer); side_step_left moves it sideways.
MATRICES = {
    "forward_walk_left": np.array([[1.0, 0.0], [0.0, 10.0]]),
    "side_step_left": np.array([[10.0, 0.0], [0.0, 1.0]]),
}


def bare(k: float = 1.0, grid: int = 0, within: float = 1.0, **choices: object) -> SelectorConfig:
    """Eq. 12 as the paper writes it, with receiver weight ``k``, the parameter ``grid`` weighed
    within ``within`` steps, and ``choices`` of the selector's own on top."""
    plain = {
        "k_receiver": k,
        "som_radius": 0,
        "param_grid": grid,
        "grid_within_steps": within,
        "receiver_per_step": False,
        "steps_beyond": 0.0,
        "k_far": 0.0,
        "all_near": False,
    }
    return SelectorConfig.model_validate(plain | choices)


def started(maps: ApproachMaps, config: SelectorConfig | None = None) -> ApproachSelector:
    """A selector past its look; eq. 12 in pixels unless ``config`` says otherwise (the tests'
    balls are 4 steps out, where the default counts steps)."""
    selector = ApproachSelector(description(), config or SelectorConfig(steps_beyond=0.0))
    selector.set_model(MAPS_MODEL, maps)
    look = selector.on_request(ModuleRequest(robot="hoap1", module="approach"))
    assert isinstance(look[0], PrimitiveCommand) and look[0].primitive == "idle"
    return selector


def finish(selector: ApproachSelector, ball, knee) -> list:  # type: ignore[no-untyped-def]
    seq = selector.driver.pending.seq  # type: ignore[union-attr]
    status = PrimitiveStatus(robot="hoap1", command_seq=seq, primitive="idle", state="done")
    assert selector.on_status(status) == []
    return selector.on_cues(cues(ball, knee, seq))


def test_picks_the_primitive_whose_forward_model_fits_eq_12_best() -> None:
    """s_ball = (0, 40), n_step = 4, s̃ = (0, 10); s_re = (0, 0) (receiver centred).

    forward: a = (0, 1) realises s̃; the receiver moves 4·(0, 10) → V = 0 + k/4·40.
    side step: a = (0, 10) clamps to (0, 1) → f = (0, 1) → V = 9 + k/4·4.
    """
    maps = fake_maps(MATRICES)
    config = SelectorConfig(k_receiver=0.1, steps_beyond=0.0)
    decision, command = finish(started(maps, config), ball=(80.0, 60.0), knee=(80.0, 30.0))
    assert isinstance(decision, SelectorDecision) and isinstance(command, PrimitiveCommand)
    assert decision.chosen == command.primitive == "forward_walk_left"
    assert decision.values == pytest.approx(
        {"forward_walk_left": 1.0, "side_step_left": 9.1}, abs=1e-3
    )
    assert command.params == pytest.approx({"p1": 0.0, "p2": 1.0}, abs=1e-5)
    _, _, n_step = evaluate(
        maps, np.array([80.0, 60.0]), np.array([80.0, 30.0]), np.array(TARGET_PX), bare(k=0.1)
    )
    assert n_step == pytest.approx(4.0)


def test_the_receiver_term_weighs_with_k() -> None:
    """With k = 2 the receiver's predicted drift (4·10 px a step against 1) outweighs the
    ball's 9 px."""
    config = SelectorConfig(k_receiver=2.0, steps_beyond=0.0)
    decision, _ = finish(started(fake_maps(MATRICES), config), ball=(80.0, 60.0), knee=(80.0, 30.0))
    assert decision.chosen == "side_step_left"
    assert decision.values == pytest.approx(
        {"forward_walk_left": 20.0, "side_step_left": 11.0}, abs=1e-3
    )


def test_the_literal_receiver_term_grows_with_n_step() -> None:
    """k ‖s_re − n_step f‖ taken literally: at k = 0.5 the 40 px of drift over 4 steps outweigh
    the ball's 9 px, where the per-step term (10 px a step) does not."""
    literal = SelectorConfig(k_receiver=0.5, receiver_per_step=False, steps_beyond=0.0)
    selector = started(fake_maps(MATRICES), literal)
    decision, _ = finish(selector, ball=(80.0, 60.0), knee=(80.0, 30.0))
    assert decision.chosen == "side_step_left"
    assert decision.values == pytest.approx(
        {"forward_walk_left": 20.0, "side_step_left": 11.0}, abs=1e-3
    )
    per_step = SelectorConfig(k_receiver=0.5, steps_beyond=0.0)
    decision, _ = finish(
        started(fake_maps(MATRICES), per_step), ball=(80.0, 60.0), knee=(80.0, 30.0)
    )
    assert decision.chosen == "forward_walk_left"


def test_parameters_are_clamped_to_their_range() -> None:
    slow = {"forward_walk_left": np.array([[0.5, 0.0], [0.0, 1.0]])}  # needs a_2 = 10 for s̃
    _, command = finish(started(fake_maps(slow)), ball=(80.0, 60.0), knee=(80.0, 30.0))
    assert command.params["p2"] == 1.0
    assert all(0.0 <= v <= 1.0 for v in command.params.values())


def test_a_missing_ball_asks_for_a_search_instead_of_acting() -> None:
    selector = started(fake_maps(MATRICES))
    out = finish(selector, ball=None, knee=(80.0, 30.0))
    assert len(out) == 1 and isinstance(out[0], SelectorDecision)
    assert out[0].reason == "search: ball not seen" and not out[0].chosen
    assert selector.module is None  # nothing more is sent until the next request


def test_a_receiver_out_of_view_leaves_only_the_ball_term() -> None:
    unseen, _ = finish(started(fake_maps(MATRICES)), ball=(80.0, 60.0), knee=None)
    config = SelectorConfig(k_receiver=0.0, steps_beyond=0.0)
    ball_only, _ = finish(
        started(fake_maps(MATRICES), config), ball=(80.0, 60.0), knee=(80.0, 30.0)
    )
    assert unseen.chosen and unseen.values == pytest.approx(ball_only.values)


def test_the_robots_own_knees_are_not_the_receiver() -> None:
    maps = fake_maps(MATRICES)
    maps.own_px = np.array([[80.0, 30.0]])
    seen_self, _ = finish(started(maps), ball=(80.0, 60.0), knee=(80.5, 29.0))
    ball_only, _ = finish(
        started(fake_maps(MATRICES), SelectorConfig(k_receiver=0.0, steps_beyond=0.0)),
        ball=(80.0, 60.0),
        knee=None,
    )
    assert seen_self.values == pytest.approx(ball_only.values)


def test_arrival_stops_without_a_command() -> None:
    out = finish(started(fake_maps(MATRICES)), ball=(81.0, 99.0), knee=(82.0, 30.0))
    assert len(out) == 1 and out[0].reason.startswith("arrived")


def test_an_approach_ends_after_the_steps_its_request_allows() -> None:
    selector = ApproachSelector(description(), SelectorConfig(steps_beyond=0.0))
    selector.set_model(MAPS_MODEL, fake_maps(MATRICES))
    selector.on_request(ModuleRequest(robot="hoap1", module="approach", max_steps=2))
    steps = [finish(selector, ball=(80.0, 60.0), knee=(80.0, 30.0)) for _ in range(2)]
    assert all(isinstance(out[-1], PrimitiveCommand) for out in steps)
    [end] = finish(selector, ball=(80.0, 60.0), knee=(80.0, 30.0))
    assert isinstance(end, SelectorDecision) and end.reason == "no arrival in 2 steps"
    assert selector.module is None


def test_no_maps_no_action() -> None:
    selector = ApproachSelector(description())
    selector.on_request(ModuleRequest(robot="hoap1", module="approach"))
    out = finish(selector, ball=(80.0, 60.0), knee=(80.0, 30.0))
    assert out[0].reason.startswith("no maps")


#: A curve walk: a_1 turns (sweeps everything in view sideways), a_2 strides (brings it closer).
CURVE = {"curve_walk_left": np.array([[20.0, 0.0], [0.0, 2.0]])}


def test_near_the_ball_eq_12_also_weighs_a_grid_of_parameters() -> None:
    """s_ball = (0, 2), n_step = 1; s_re = 20 (receiver left of centre). g_p^i answers a = (0, 1)
    (no turn): V = 0 + 2·‖(20, −2)‖ = 40.2; the grid's turn on the spot a = (1, 0):
    V = ‖(−20, 2)‖ + 0 = 20.1 (with the stride too, (1, 1): 20 + 2·2 = 24)."""
    knee = (60.0, 30.0)
    inverse_only = SelectorConfig(k_receiver=2.0, param_grid=0)
    decision, _ = finish(started(fake_maps(CURVE), inverse_only), ball=(80.0, 98.0), knee=knee)
    assert decision.values["curve_walk_left"] == pytest.approx(40.2, abs=0.01)
    assert decision.params == pytest.approx({"p1": 0.0, "p2": 1.0}, abs=1e-5)
    config = SelectorConfig(k_receiver=2.0, param_grid=3)
    decision, _ = finish(started(fake_maps(CURVE), config), ball=(80.0, 98.0), knee=knee)
    assert decision.values["curve_walk_left"] == pytest.approx(20.1, abs=0.01)
    assert decision.params == pytest.approx({"p1": 1.0, "p2": 0.0}, abs=1e-5)


def test_far_from_the_ball_the_grid_is_not_weighed() -> None:
    """n_step = 4 > 2: the receiver term's 4× drift would make standing still the best."""
    maps, ball, knee = fake_maps(CURVE), np.array([80.0, 60.0]), np.array([60.0, 30.0])
    target = np.array(TARGET_PX)
    with_grid = evaluate(maps, ball, knee, target, bare(k=2.0, grid=3, within=2.0))
    without = evaluate(maps, ball, knee, target, bare(k=2.0))
    assert with_grid[1] == pytest.approx(without[1])
    assert with_grid[0]["curve_walk_left"] == pytest.approx([0.0, 1.0], abs=1e-5)
    assert evaluate(maps, ball, knee, target, bare(k=2.0, grid=3, within=4.0))[1] != (
        pytest.approx(without[1])
    )


def test_n_step_divides_by_the_flow_a_step_gave_near_the_ball() -> None:
    """Thirty samples near the ball each brought it 2 px closer: n_step = 40 / 2, not 40 / 10."""
    maps = fake_maps(MATRICES)
    maps.ball_r_px = np.random.default_rng(0).normal((80.0, 60.0), 3.0, (30, 2))
    maps.ball_dr_px = np.tile([0.0, 2.0], (30, 1))
    _, _, n_step = evaluate(maps, np.array([80.0, 60.0]), None, np.array(TARGET_PX), bare())
    assert n_step == pytest.approx(20.0)


def test_parameter_grid_spans_the_unit_square() -> None:
    grid = parameter_grid(3)
    assert grid.shape == (9, 2) and {tuple(row) for row in grid} >= {(0.0, 0.0), (1.0, 0.5)}
    assert parameter_grid(0).shape == (0, 2)


def test_far_out_eq_12_counts_steps_and_turns_toward_ball_and_receiver() -> None:
    """Ball at (40, 40), target (80, 100): s_ball = (40, 60), n_step = 72.1 / 10 = 7.2 > 2,
    s̃ = (5.5, 8.3), ‖s̃‖ = 10 px a step; the receiver sits 20 px left of centre.

    In pixels (the grid is not scored this far out) g_p answers a = (0.28, 1): a fifth of a
    turn. Counting steps, the full turn with the full stride, a = (1, 1), flows (20, 2): the ball
    is then ‖(20, 58)‖ / 10 = 6.1 steps out, 1 + 6.1 − 7.2 = −0.1 step, and the receiver's
    20 px of misalignment (2 steps of Δr_max) are gone: V = 10 · (−0.1 − 2) at k_far = 1."""
    maps, ball, knee = fake_maps(CURVE), np.array([40.0, 40.0]), np.array([60.0, 30.0])
    target = np.array(TARGET_PX)
    pixels = evaluate(maps, ball, knee, target, bare(grid=3, within=2.0, receiver_per_step=True))
    assert pixels[0]["curve_walk_left"] == pytest.approx([20.0 / 72.11, 1.0], abs=1e-3)
    config = bare(grid=3, within=2.0, receiver_per_step=True, steps_beyond=2.0, k_far=1.0)
    steps = evaluate(maps, ball, knee, target, config)
    assert steps[0]["curve_walk_left"] == pytest.approx([1.0, 1.0])
    n_step, after = np.hypot(40.0, 60.0) / 10.0, np.hypot(20.0, 58.0) / 10.0
    assert steps[1]["curve_walk_left"] == pytest.approx(10.0 * (1.0 + after - n_step - 2.0))


def test_a_step_on_the_spot_is_never_scored() -> None:
    """The grid's all-zero row moves nothing. A curve walk's forward net biased by 2 px down
    the image would make it fit s_ball = (0, 2) exactly (V = 0); the grid's (0, ½) is next,
    2 + 1 px (V = 1), ahead of g_p's (0, 1) at 2 + 2 px (V = 2)."""
    maps = fake_maps(CURVE)
    biased = linear_net(CURVE["curve_walk_left"] / SCALE_PX, 2)
    with torch.no_grad():
        biased.bias.copy_(torch.tensor([0.0, 2.0 / SCALE_PX]))
    maps.forward["curve_walk_left"] = biased
    ball, target = np.array([80.0, 98.0]), np.array(TARGET_PX)
    params, values, _ = evaluate(maps, ball, None, target, bare(grid=3, within=2.0))
    assert params["curve_walk_left"] == pytest.approx([0.0, 0.5])
    assert values["curve_walk_left"] == pytest.approx(1.0, abs=1e-4)


def test_g_p_clamped_to_a_step_on_the_spot_is_no_candidate() -> None:
    """A ball past the kicking position asks the forward walk for a negative stride: g_p^i's
    answer clamps to (0, 0), a step on the spot, and with no grid nothing else is scored."""
    maps = fake_maps(MATRICES)
    ball, target = np.array([80.0, 104.0]), np.array(TARGET_PX)
    params, values, _ = evaluate(maps, ball, None, target, bare())
    assert "forward_walk_left" not in values and "side_step_left" not in values
    params, values, _ = evaluate(maps, ball, None, target, bare(grid=3, within=2.0))
    assert all(p.any() for p in params.values()) and set(values) == set(MATRICES)


def _kick_net(bearings_rad: list[float]) -> KickNet:
    """A kick net that learned kicks from the ball at the target out along these bearings."""
    net = KickNet((160, 120), ["hip_yaw", "swing"])
    ball = TARGET_PX
    for b in bearings_rad:
        reached = (ball[0] + 50.0 * math.sin(b), ball[1] - 50.0 * math.cos(b))
        net.samples.append(KickSample(ball, reached, (0.5, 0.5), 2.0))
    return net


def test_for_the_pass_a_receiver_the_kick_can_aim_at_is_enough_to_arrive() -> None:
    """The ball in place, the receiver 20 px aside (0.28 rad up the image from the ball): no
    arrival straight ahead; with the kick's learned aims ±0.4 rad, arrived; ±0.2, not."""
    ball, knee = (80.0, 100.0), (100.0, 30.0)
    plain = finish(started(fake_maps(MATRICES)), ball=ball, knee=knee)
    assert isinstance(plain[-1], PrimitiveCommand), "straight ahead only: it moves on"
    for spread, arrives in ((0.4, True), (0.2, False)):
        config = SelectorConfig(steps_beyond=0.0, arrive_within_kick_aim=True)
        selector = started(fake_maps(MATRICES), config)
        selector.set_model(KICK_MODEL, _kick_net([-spread, spread]))
        out = finish(selector, ball=ball, knee=knee)
        assert (out[0].outcome == Outcome.arrived) is arrives, spread


def test_for_the_pass_the_ball_in_place_with_the_receiver_unseen_ends_partner_lost() -> None:
    config = SelectorConfig(steps_beyond=0.0, arrive_within_kick_aim=True)
    [end] = finish(started(fake_maps(MATRICES), config), ball=(80.0, 100.0), knee=None)
    assert isinstance(end, SelectorDecision) and end.outcome == Outcome.partner_lost
    far = finish(started(fake_maps(MATRICES), config), ball=(80.0, 60.0), knee=None)
    assert isinstance(far[-1], PrimitiveCommand), "a ball still to reach: it walks on"


class BallOnlySideStep(nn.Module):
    """A side step to the right that moves what lies in the image's lower half 20 px left per
    unit of a_1 and leaves the upper half (the distant receiver) in place."""

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        lower = (x[:, 1:2] > 0.0).float()
        return torch.cat([-20.0 / SCALE_PX * x[:, 2:3] * lower, 0.0 * x[:, 2:3]], dim=1)


def near_maps() -> ApproachMaps:
    """The turn of ``CURVE`` (everything 20 px right per unit) and the ball-only side step."""
    maps = fake_maps(CURVE)
    maps.forward["side_step_right"] = BallOnlySideStep()
    maps.inverse["side_step_right"] = linear_net(np.zeros((2, 2)), 2)
    maps.m[..., WALKS.index("side_step_right")] = True
    return maps


def test_near_the_ball_every_learned_primitive_is_a_candidate() -> None:
    """g_m proposes only the side step for the nil flow asked at the kicking position; near the
    ball the turn that brings the receiver (20 px left of centre) round is weighed too."""
    maps = near_maps()
    maps.m[..., WALKS.index("curve_walk_left")] = False
    ball, knee, target = np.array(TARGET_PX), np.array([60.0, 30.0]), np.array(TARGET_PX)
    som_only = evaluate(maps, ball, knee, target, bare(grid=3, within=2.0))
    assert sorted(som_only[1]) == ["side_step_right"]
    every = evaluate(maps, ball, knee, target, bare(grid=3, within=2.0, all_near=True))
    assert sorted(every[1]) == ["curve_walk_left", "side_step_right"]
    far_ball = np.array([80.0, 40.0])
    far = evaluate(maps, far_ball, knee, target, bare(grid=3, within=2.0, all_near=True))
    assert "curve_walk_left" not in far[1]


def test_looking_two_primitives_ahead_finds_the_turn_a_side_step_completes() -> None:
    """Ball in place, receiver 20 px left of centre: the full turn puts the receiver ahead and
    the ball 20 px out (V = 20), no turn leaves the receiver 20 px off (V = 20); one primitive
    cannot tell them apart. Two can: the turn then the side step (or the reverse) leave
    nothing (V = 0), while a side step alone is still 20 off whatever follows but the turn."""
    maps = near_maps()
    ball, knee, target = np.array(TARGET_PX), np.array([60.0, 30.0]), np.array(TARGET_PX)
    one = evaluate(maps, ball, knee, target, bare(grid=3, within=2.0, all_near=True))
    assert one[1] == pytest.approx({"curve_walk_left": 20.0, "side_step_right": 20.0}, abs=1e-3)
    config = bare(grid=3, within=2.0, all_near=True, look_ahead=True)
    two = evaluate(maps, ball, knee, target, config)
    assert two[1] == pytest.approx({"curve_walk_left": 0.0, "side_step_right": 0.0}, abs=1e-3)
    assert two[0]["curve_walk_left"] == pytest.approx([1.0, 0.0])
    assert two[0]["side_step_right"] == pytest.approx([1.0, 0.0])


def test_near_the_ball_a_partner_out_of_view_counts_where_it_was_last_seen() -> None:
    """Seen on an earlier frame at the left of the image, then out of view with the ball almost
    in place: eq. 12 weighs it there (so the turn towards it pays); far from the ball, or with
    the memory off, only the ball term counts."""
    ball = (TARGET_PX[0] + 5.0, TARGET_PX[1])

    def decided(config: SelectorConfig, at: tuple[float, float], knee: tuple[float, float] | None):  # type: ignore[no-untyped-def]
        selector = ApproachSelector(description(), config)
        selector.set_model(MAPS_MODEL, near_maps())
        selector.seen(cues(None, (20.0, 30.0)))  # before the approach was asked for
        selector.on_request(ModuleRequest(robot="hoap1", module="approach"))
        return finish(selector, ball=at, knee=knee)[0]

    config = SelectorConfig(steps_beyond=0.0)
    remembered = decided(config, ball, None)
    assert remembered.reason.endswith("s_re 60.0 (remembered)")
    assert remembered.values == pytest.approx(decided(config, ball, (20.0, 30.0)).values)
    assert remembered.chosen == "curve_walk_left"
    forgot = decided(config.model_copy(update={"remember_partner": False}), ball, None)
    assert forgot.reason.endswith("s_re none") and forgot.chosen == "side_step_right"
    far = decided(config, (80.0, 40.0), None)
    assert far.reason.endswith("s_re none")


@pytest.mark.parametrize("in_play", [True, False])
def test_a_step_that_keeps_not_doing_what_its_net_says_loses_its_place(in_play: bool) -> None:
    """The forward walk is predicted to bring the ball 10 px in (V = 1 against the side step's
    9.1, as above) but leaves it where it was, again and again: corrected in play, by the third
    time the side step wins; without, the robot walks on the spot for ever."""
    config = SelectorConfig(k_receiver=0.1, steps_beyond=0.0, correct_in_play=in_play)
    selector = started(fake_maps(MATRICES), config)
    chosen = [finish(selector, ball=(80.0, 60.0), knee=(80.0, 30.0))[0].chosen for _ in range(5)]
    if in_play:
        assert chosen[:3] == ["forward_walk_left"] * 3 and chosen[3] == "side_step_left"
    else:
        assert chosen == ["forward_walk_left"] * 5


def test_a_partner_glimpsed_during_the_primitive_counts_as_seen() -> None:
    """Its knees on a frame of the running primitive but not on its last: it is where it was
    glimpsed, for eq. 12 and for the arrival."""
    selector = started(near_maps())
    selector.seen(cues(None, (81.0, 30.0)))
    [arrived] = finish(selector, ball=TARGET_PX, knee=None)
    assert arrived.outcome == Outcome.arrived
    off = started(near_maps(), SelectorConfig(steps_beyond=0.0, remember_partner=False))
    off.seen(cues(None, (81.0, 30.0)))
    assert finish(off, ball=TARGET_PX, knee=None)[0].reason.endswith("s_re none")
