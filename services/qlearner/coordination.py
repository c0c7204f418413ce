"""Stage 4 of the motion sketch (this project's design): pursuit and avoidance coordinated.

:class:`Coordinator` switches between four modes, one decision at a time:

* ``pursue`` — stage 2's learned pursuit, while nothing is in the way (straight ahead at a far
  target in the middle of the view);
* ``avoid`` — an obstacle is in the way: the action that stage 1's own motion model predicts
  moves the obstacle's windows out of the robot's path fastest, without driving at it (a turn
  away, or backing off when it fills the view);
* ``pass`` — once it is out of the way, a few actions straight ahead, so the robot gets past
  the obstacle before pursuit turns it back towards the target behind it;
* ``search`` — the target is out of view. Where the robot has seen it this episode, it turns
  towards where it went (:class:`TargetMemory`: its bearing carried through each action by the
  turn that stage 1's flow shows), and where that bearing is in view but the target is not
  (hidden behind the box), it goes round: turns away from it and drives ahead a few actions
  (:class:`Detour`). Before the first sighting, pursuit's own lost-state action (a turn) for a
  while, then a few actions straight ahead, and again (:class:`Search`).

Why not §4.3's avoidance by obstacle-tracking values: flow finds a 20 cm box only from about
0.3 m (at 1 m it covers less than one of the 7 × 7 windows and flows like the floor behind it),
so avoidance has five actions left, and the tracking table learned from 30 episodes ranks them
too noisily: run over the bus and in process, the robot pressed on into the box in most
coordination episodes. The motion model is exact enough to say which way a window will move.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from services.models.motion_basis import MotionBasis
from services.perception.percepts import Percept, PerceptConfig, grid_shape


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


def turn_rates(flows_px: np.ndarray, columns: int) -> np.ndarray:
    """Per action, the image's sideways flow along its centre column (px per frame, + right).

    Why the centre column: there driving straight moves the floor only down the image, and a
    turn moves everything sideways by the same f·ω whatever its distance, so this is the turn
    alone, in the robot's own learned terms."""
    centre = np.arange(flows_px.shape[1]) % columns == columns // 2
    return flows_px[:, centre, 0].mean(axis=1)


def drive_rates(flows_px: np.ndarray, columns: int) -> np.ndarray:
    """Per action, the floor's downward flow along the centre column: + ahead, − reversing."""
    centre = np.arange(flows_px.shape[1]) % columns == columns // 2
    return flows_px[:, centre, 1].mean(axis=1)


def reversing(flows_px: np.ndarray, columns: int) -> np.ndarray:
    """Per action, whether it backs the robot up: the floor moves up the image by more than a
    tenth of its sideways flow (a spin on the spot moves it up a little, a pivot on one wheel
    going back a sixth of its turn)."""
    drive = drive_rates(flows_px, columns)
    return drive < -0.1 * np.abs(turn_rates(flows_px, columns)) - 0.05


@dataclass
class TargetMemory:
    """The target's bearing (radians, + right of the heading) since it was last seen: each
    action shifts it by the turn the action's expected flow shows (things far away move with
    the turn alone). Why: the learned lost states say only on which side it left, and the box
    hides it right in front, where turning towards its last side only swept the view to and
    fro (most coordination episodes ran out of time that way)."""

    bearing: float | None = None
    unseen_for: int = 0

    def seen(self, bearing: float) -> None:
        self.bearing, self.unseen_for = bearing, 0

    def moved(self, shift_rad: float) -> None:
        """One action without a sighting; ``shift_rad`` is how far things in view moved."""
        if self.bearing is not None:
            self.bearing = math.remainder(self.bearing + shift_rad, math.tau)
            self.unseen_for += 1


@dataclass
class Detour:
    """Going round something that hides the target: turn until the remembered bearing is
    ``detour_away_rad`` off to one side, then ``detour_actions`` straight ahead."""

    side: float
    """+1: the target is kept on the robot's right (it turns left), −1 the other way."""
    driven: int = 0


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
    clear_decisions: int = 4
    """An avoidance goes on until the obstacle has been out of the way this many decisions in
    a row, turning to the side it chose first: its windows flicker (a static box flows like
    the floor while the robot turns), and deciding afresh each time turned the robot back
    and forth in front of the box. Four, not two: a box 0.4 m away leaves the windows (±33°)
    while the straight pass still brushes it (a 0.3 m berth needs 49°), and after two the
    robot scraped its side during the pass; the two more turns (≈ 12° each) give the berth."""
    approach_weight: float = 2.0
    """How much an avoidance action is penalised per pixel it moves the obstacle down the
    image (towards the robot)."""
    drive_weight: float = 1.0
    """How much an avoidance action is penalised per pixel it drives the floor at the centre:
    a pivot on one wheel swings the body round beside the obstacle, a spin turns it in place
    (on the 20 evaluation starts with the same tables, 0 → 1 took collisions from 19 of 40 to
    11 of 40, seeds 0 and 1)."""
    outward_cap_px: float = 4.0
    """Moving the obstacle outwards faster than this earns nothing more: a quick spin's flow
    leaves the block matcher's search and makes phantom obstacles of the floor."""
    hidden_after: int = 2
    """Decisions the remembered bearing is in view without the target before it counts as
    hidden (a far target's blob can drop out for a frame)."""
    detour_away_rad: float = 0.7
    detour_actions: int = 6
    """A detour turns the remembered target this far off (40°, near the edge of the camera's
    90° view) and drives this many actions (≈ 0.45 m: about 0.3 m sideways, past a 0.2 m box
    1 m ahead)."""
    far_below: float = PerceptConfig.small_below
    """A target seen smaller than this (its side as a fraction of the width: pursuit's small
    state, beyond ~1.4 m, so it follows that threshold) …"""
    ahead_within: float = 0.1
    """… and within this fraction of the width of the centre is driven at straight ahead, not
    by pursuit's table: far states are the least visited while learning (the easy missions
    start near), and seed 1's table turned to and fro on the spot before a centred target
    2.4 m away until the episode ran out (with the shuttle parked, 8 of its 20 coordination
    starts; 2 with this)."""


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
    flows_px: np.ndarray,
    percept: Percept,
    config: CoordinationConfig,
    side: float = 0.0,
    columns: int = 7,
) -> int:
    """The action whose expected flow moves the obstacle's windows outwards (towards
    ``side``, +1 right, −1 left; 0: the side the obstacle is on) the most, less
    ``approach_weight`` per pixel it moves them down the image and ``drive_weight`` per pixel
    it drives the floor at the centre; when the obstacle fills the view, the one moving it up
    most (backing off). Only a touch backs off: the camera cannot see behind, and turning away
    by reversing backed the robot into the box it had just passed (in most of the collisions
    that avoidance made). ``flows_px`` is (actions, windows, 2), from stage 1's basis."""
    cells = sorted(percept.cells)
    mean = flows_px[:, cells].mean(axis=1)
    if percept.touching:
        return int(np.argmin(mean[:, 1]))
    side = side or side_of(percept)
    outward = np.minimum(side * mean[:, 0], config.outward_cap_px)
    score = outward - config.approach_weight * np.maximum(mean[:, 1], 0.0)
    score -= config.drive_weight * np.abs(drive_rates(flows_px, columns))
    # Only what moves it out by a pixel a frame: where every such action also brought it
    # nearer, standing still (whose learned flow is near zero, not zero) scored best, and a
    # robot facing a wall stood there for the rest of the episode.
    allowed = ~reversing(flows_px, columns)
    score[~(allowed & (side * mean[:, 0] >= 1.0))] = -np.inf
    if not np.isfinite(score).any():
        score = np.where(allowed, side * mean[:, 0], -np.inf)
    return int(np.argmax(score))


@dataclass
class Coordinator:
    """Stage 4's mode switch; ``decide`` gives (action, mode) for one decision."""

    flows_px: np.ndarray
    """Expected floor flow per action and window, (actions, windows, 2)."""
    columns: int
    forward: int
    config: CoordinationConfig = field(default_factory=CoordinationConfig)
    focal_px: float = 0.0
    """The pinhole's focal length; 0: no bearings, so no memory of the target (only Search)."""
    width_px: int = 0
    search: Search = field(default_factory=Search)
    memory: TargetMemory = field(default_factory=TargetMemory)
    detour: Detour | None = None
    passing: int = 0
    side: float = 0.0
    """+1 / −1 while avoiding (the side the obstacle is pushed to), 0 otherwise."""
    clear_for: int = 0
    avoid_action: int = 0
    backed_off: int = 0

    @classmethod
    def from_basis(
        cls,
        basis: MotionBasis,
        actions: list[str],
        config: CoordinationConfig | None = None,
        focal_px: float = 0.0,
        width_px: int = 0,
    ) -> Coordinator:
        flows = np.array([basis.expected_flow_px(a) for a in actions])
        _, columns = grid_shape(np.asarray(basis.centers_px))
        return cls(
            flows,
            columns,
            forward_action(flows),
            config or CoordinationConfig(),
            focal_px,
            width_px,
        )

    @cached_property
    def turns(self) -> np.ndarray:
        """:func:`turn_rates` of the actions (fixed with the basis; read every decision)."""
        return turn_rates(self.flows_px, self.columns)

    def reset(self) -> None:
        """A new episode."""
        self.search, self.passing, self.side, self.clear_for = Search(), 0, 0.0, 0
        self.backed_off, self.memory, self.detour = 0, TargetMemory(), None

    def _remember(self, target: Percept | None, last: int | None, frames: float) -> None:
        if self.focal_px <= 0.0:
            return
        if target is not None:
            self.memory.seen(math.atan((target.x_frac - 0.5) * self.width_px / self.focal_px))
        elif last is not None:
            self.memory.moved(self.turns[last] * frames / self.focal_px)

    def _turn_towards(self, bearing: float) -> int:
        """The turn on the spot that brings ``bearing`` to the centre fastest (the image moves
        against the turn: a target on the right needs the image to move left)."""
        drive = np.abs(drive_rates(self.flows_px, self.columns))
        return int(np.argmax(-math.copysign(1.0, bearing) * self.turns - drive))

    def _find(self) -> tuple[int, str] | None:
        """Search by the remembered bearing (None: nothing remembered, or it is in view and
        not yet counted hidden: pursuit's own lost-state action goes on)."""
        bearing = self.memory.bearing
        if bearing is None:
            return None
        config = self.config
        if self.detour is not None:
            if self.detour.side * bearing < config.detour_away_rad and not self.detour.driven:
                return self._turn_towards(-self.detour.side), "search"
            if self.detour.driven < config.detour_actions:
                self.detour.driven += 1
                return self.forward, "search"
            self.detour = None
        # Look at it first (within the view's inner half, where its blob is whole).
        if abs(bearing) > 0.5 * math.atan(self.width_px / 2.0 / self.focal_px):
            return self._turn_towards(bearing), "search"
        if self.memory.unseen_for >= config.hidden_after:
            self.detour = Detour(side=1.0 if bearing >= 0.0 else -1.0)
            return self._turn_towards(-self.detour.side), "search"
        return None

    def decide(
        self,
        target: Percept | None,
        obstacle: Percept | None,
        pursue: int,
        last: int | None = None,
        frames: float = 1.0,
    ) -> tuple[int, str]:
        """``pursue`` is pursuit's greedy action for the target's state; ``last`` the action
        just run (for ``frames`` frame pairs), which moved the remembered target."""
        self._remember(target, last, frames)
        if target is not None:
            self.detour = None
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
            self.avoid_action = avoiding_action(
                self.flows_px, obstacle, self.config, self.side, self.columns
            )
            return self.avoid_action, "avoid"
        elif self.side:
            self.clear_for += 1
            if self.clear_for < self.config.clear_decisions:
                return self.avoid_action, "avoid"
            self.side = 0.0
        if self.passing > 0:
            self.passing -= 1
            return self.forward, "pass"
        if target is None and (found := self._find()) is not None:
            return found
        if self.search.step(target is not None) == "drive":
            return self.forward, "search"
        if target is not None and self._far_ahead(target):
            return self.forward, "pursue"
        return pursue, "pursue"

    def _far_ahead(self, target: Percept) -> bool:
        """Whether the target is far and straight ahead (``far_below``, ``ahead_within``)."""
        small = target.size_frac < self.config.far_below
        return small and abs(target.x_frac - 0.5) <= self.config.ahead_within
