"""Home distance: only the robot whose own steps brought it nearer its partner steps back."""

from __future__ import annotations

import numpy as np

from schemas.commands import ParamSpec, PrimitiveCommand, PrimitiveSpec
from services.models.approach_maps import ApproachMaps
from services.selector.home import Home

WALK = PrimitiveSpec(
    name="forward_walk_left",
    module="approach",
    params=[ParamSpec(name="stride", min=0.0, max=1.0, unit="", meaning="")],
)


class _Maps:
    """Forward nets that bring a floor point 1.5 px lower per full stride."""

    learned = ("forward_walk_left",)

    def predict_flow_px(self, primitive: str, r_px: np.ndarray, a: np.ndarray) -> np.ndarray:
        return np.array([[0.0, 1.5 * float(a[0])]])


MAPS: ApproachMaps = _Maps()  # type: ignore[assignment]


def _walk(seq: int, stride: float = 1.0, primitive: str = "forward_walk_left") -> PrimitiveCommand:
    return PrimitiveCommand(seq=seq, robot="hoap1", primitive=primitive, params={"stride": stride})


def test_the_robot_that_walked_nearer_steps_back_and_the_one_that_stood_does_not() -> None:
    walker, stander = Home(2.0), Home(2.0)
    for home in (walker, stander):
        assert not home.back_due(np.array([80.0, 30.0]))  # home: the first sight
    for seq in (1, 2):
        walker.moved(_walk(seq), MAPS, {WALK.name: WALK})
    assert walker.advance_px == 3.0
    nearer = np.array([80.0, 34.0])
    assert walker.back_due(nearer)
    assert not stander.back_due(nearer)
    assert not walker.back_due(np.array([80.0, 31.0]))  # within home_px


def test_each_command_counts_once_and_one_without_a_net_adds_nothing() -> None:
    home = Home(2.0)
    walk = _walk(1, stride=0.5)
    home.moved(walk, MAPS, {WALK.name: WALK})  # before the first sight: nothing to count against
    home.nearer_px(np.array([80.0, 30.0]))
    for command in (_walk(2, 0.5), _walk(2, 0.5), _walk(3, primitive="idle")):
        home.moved(command, MAPS, {WALK.name: WALK})
    assert home.advance_px == 0.75


def test_without_own_steps_any_nearer_partner_sends_the_robot_back() -> None:
    home = Home(2.0)
    home.nearer_px(np.array([80.0, 30.0]))
    assert home.back_due(np.array([80.0, 33.0]), own_steps=False)
