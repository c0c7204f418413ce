"""Stage 4 of the motion sketch (this project's design): pursuit and avoidance coordinated.

:class:`Coordinator` switches between four modes, one decision at a time:

* ``pursue`` — stage 2's learned pursuit, while nothing is in the way;
* ``avoid`` — an obstacle is in the way: the action that stage 1's own motion model predicts
  moves the obstacle's windows out of the robot's path fastest, without driving at it (a turn
  away, or backing off when it fills the view);
* ``pass`` — once it is out of the way, a few actions straight ahead, so the robot gets past
  the obstacle before pursuit turns it back towards the target behind it;
* ``search`` — the target is out of view: pursuit's own lost-state action (a turn) for a
  while, then a few actions straight ahead, and again (:class:`Search`).

Why not §4.3's avoidance by obstacle-tracking values: flow finds a 20 cm box only from about
0.3 m (at 1 m it covers less than one of the 7 × 7 windows and flows like the floor behind it),
so avoidance has five actions left, and the tracking table learned from 30 episodes ranks them
too noisily: run over the bus and in process, the robot pressed on into the box in most
coordination episodes. The motion model is exact enough to say which way a window will move.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from services.learner.motion_basis import MotionBasis
from services.qlearner.core import Percept, grid_shape


def forward_action(flows_px: np.ndarray) -> int:
    """The action that drives straight ahead, from the expected floor flows alone (actions ×
    windows × 2): the camera looks forward and down, so driving forward moves the floor down
    the image and turning moves it sideways (largest mean downward flow less the mean
    sideways flow)."""
    mean = flows_px.mean(axis=1)
    return int(np.argmax(mean[:, 1] - np.abs(mean[:, 0])))


def side_of(percept: Percept) -> float:
    """+1 for an obstacle right of the centre (pushed further right), −1 left of it."""
    return 1.0 if percept.x_frac >= 0.5 else -1.0


@dataclass
class Search:
    """The search for a target out of view: pursuit's own lost-state actions (a turn towards
    where it was last seen) for ``turn_actions`` decisions, then ``drive_actions`` straight
    ahead, and again. Why: a target hidden behind an obstacle stays hidden however long the
    robot turns; only a new viewpoint shows it (pursuit alone reached 0 of 20 such starts)."""

    turn_actions: int = 16
    drive_actions: int = 6
    lost_for: int = 0

    def step(self, seen: bool) -> str:
        """ "pursue" while the target is seen, else "turn" or "drive"."""
        if seen:
            self.lost_for = 0
            return "pursue"
        self.lost_for = self.lost_for % (self.turn_actions + self.drive_actions) + 1
        return "turn" if self.lost_for <= self.turn_actions else "drive"


@dataclass(frozen=True)
class CoordinationConfig:
    """When an obstacle is in the way, and how the robot gets past it."""

    min_size: float = 5 / 49
    """Obstacles covering fewer of the windows are too far (or too doubtful) to matter."""
    widen: float = 1.0
    """An obstacle is in the way when the image's centre column lies within its columns,
    widened on each side by this many times its own width: the robot is about as wide as a
    box, so at any distance its path covers about one box width either side of the box."""
    pass_actions: int = 6
    """Actions straight ahead after an avoidance (≈ 0.3 m: past a 0.2 m box)."""
    back_off_actions: int = 3
    """Backing off from an obstacle that fills the view is tried this many times in a row,
    then driving ahead as many, and again: a robot pinned against a wall behind it sees the
    whole view stand out (it expects the floor to move and nothing moves), and backing off
    or turning on the spot held it there for the rest of the episode."""
    clear_decisions: int = 2
    """An avoidance goes on until the obstacle has been out of the way this many decisions in
    a row, turning to the side it chose first: its windows flicker (a static box flows like
    the floor while the robot turns), and deciding afresh each time turned the robot back
    and forth in front of the box."""
    approach_weight: float = 2.0
    """How much an avoidance action is penalised per pixel it moves the obstacle down the
    image (towards the robot)."""
    outward_cap_px: float = 4.0
    """Moving the obstacle outwards faster than this earns nothing more: a quick spin's flow
    leaves the block matcher's search and makes phantom obstacles of the floor."""


def column_extent(percept: Percept, columns: int) -> tuple[float, float]:
    """The fractions of the width the obstacle's windows span (left edge, right edge)."""
    cols = [cell % columns for cell in percept.cells]
    return min(cols) / columns, (max(cols) + 1) / columns


def in_the_way(percept: Percept | None, columns: int, config: CoordinationConfig) -> bool:
    """Whether the obstacle lies across the robot's path."""
    if percept is None or not percept.cells or percept.size_frac < config.min_size:
        return False
    left, right = column_extent(percept, columns)
    margin = config.widen * (right - left)
    return left - margin <= 0.5 <= right + margin


def avoiding_action(
    flows_px: np.ndarray, percept: Percept, config: CoordinationConfig, side: float = 0.0
) -> int:
    """The action whose expected flow moves the obstacle's windows outwards (towards
    ``side``, +1 right, −1 left; 0: the side the obstacle is on) the most, less
    ``approach_weight`` per pixel it moves them down the image; when the obstacle fills the
    view, the one moving it up most (backing off). ``flows_px`` is (actions, windows, 2), from
    stage 1's basis."""
    cells = sorted(percept.cells)
    mean = flows_px[:, cells].mean(axis=1)
    if percept.touching:
        return int(np.argmin(mean[:, 1]))
    side = side or side_of(percept)
    outward = np.minimum(side * mean[:, 0], config.outward_cap_px)
    score = outward - config.approach_weight * np.maximum(mean[:, 1], 0.0)
    best = np.flatnonzero(score >= score.max() - 1e-9)
    # Among equals, the turn on the spot: a pivot on one wheel sweeps the robot's rear round.
    drive = np.abs(flows_px[best, :, 1].mean(axis=1))
    return int(best[np.argmin(drive)])


@dataclass
class Coordinator:
    """Stage 4's mode switch; ``decide`` gives (action, mode) for one decision."""

    flows_px: np.ndarray
    """Expected floor flow per action and window, (actions, windows, 2)."""
    columns: int
    forward: int
    config: CoordinationConfig = field(default_factory=CoordinationConfig)
    search: Search = field(default_factory=Search)
    passing: int = 0
    side: float = 0.0
    """+1 / −1 while avoiding (the side the obstacle is pushed to), 0 otherwise."""
    clear_for: int = 0
    avoid_action: int = 0
    backed_off: int = 0

    @classmethod
    def from_basis(
        cls, basis: MotionBasis, actions: list[str], config: CoordinationConfig | None = None
    ) -> Coordinator:
        flows = np.array([basis.expected_flow_px(a) for a in actions])
        _, columns = grid_shape(np.asarray(basis.centers_px))
        return cls(flows, columns, forward_action(flows), config or CoordinationConfig())

    def reset(self) -> None:
        """A new episode."""
        self.search, self.passing, self.side, self.clear_for = Search(), 0, 0.0, 0
        self.backed_off = 0

    def decide(
        self, target: Percept | None, obstacle: Percept | None, pursue: int
    ) -> tuple[int, str]:
        """``pursue`` is pursuit's greedy action for the target's state."""
        touching = target is not None and target.touching
        if touching:
            self.passing, self.side = 0, 0.0
        elif in_the_way(obstacle, self.columns, self.config):
            assert obstacle is not None
            self.side = self.side or side_of(obstacle)
            self.clear_for, self.passing = 0, self.config.pass_actions
            cycle = 2 * self.config.back_off_actions
            self.backed_off = self.backed_off % cycle + 1 if obstacle.touching else 0
            if self.backed_off > self.config.back_off_actions:
                return self.forward, "avoid"
            self.avoid_action = avoiding_action(self.flows_px, obstacle, self.config, self.side)
            return self.avoid_action, "avoid"
        elif self.side:
            self.clear_for += 1
            if self.clear_for < self.config.clear_decisions:
                return self.avoid_action, "avoid"
            self.side = 0.0
        if self.passing > 0:
            self.passing -= 1
            return self.forward, "pass"
        if self.search.step(target is not None) == "drive":
            return self.forward, "search"
        return pursue, "pursue"
