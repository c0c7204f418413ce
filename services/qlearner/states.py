"""Percepts to the motion-sketch paper's visual states (§4), which index the Q-table, and
their names for reports."""

from __future__ import annotations

from services.models.q_table import GROWTH, LOST_LEFT, LOST_RIGHT, MOVES, POSITIONS, SIZES
from services.perception.percepts import Percept, PerceptConfig


class Quantiser:
    """Percepts → the paper's visual sub-state (0 … 82); remembers the previous percept."""

    def __init__(self, small_below: float, large_from: float, config: PerceptConfig) -> None:
        self.small_below, self.large_from = small_below, large_from
        self.config = config
        self.previous: Percept | None = None
        self.last_seen_x = 0.5

    @classmethod
    def for_target(cls, config: PerceptConfig) -> Quantiser:
        return cls(config.small_below, config.large_from, config)

    @classmethod
    def for_obstacle(cls, config: PerceptConfig) -> Quantiser:
        return cls(config.obstacle_small_below, config.obstacle_large_from, config)

    def reset(self) -> None:
        """Forget the previous percept (a new episode)."""
        self.previous, self.last_seen_x = None, 0.5

    def visual_state(self, now: Percept | None) -> int:
        """The sub-state of ``now`` given the previous percept; then remember ``now``."""
        before, self.previous = self.previous, now
        if now is None:
            return LOST_LEFT if self.last_seen_x < 0.5 else LOST_RIGHT
        self.last_seen_x = now.x_frac
        position = 0 if now.x_frac < 1 / 3 else (1 if now.x_frac < 2 / 3 else 2)
        size = (
            0 if now.size_frac < self.small_below else (1 if now.size_frac < self.large_from else 2)
        )
        move = growth = 1
        if before is not None:
            dx = now.x_frac - before.x_frac
            move = 1 if abs(dx) < self.config.move_frac else (0 if dx < 0 else 2)
            ratio = now.size_frac / max(before.size_frac, 1e-6) - 1.0
            growth = 1 if abs(ratio) < self.config.grow_ratio else (0 if ratio < 0 else 2)
        return ((position * 3 + size) * 3 + move) * 3 + growth


def describe_visual_state(visual: int) -> str:
    """A readable name of a visual sub-state (reports, tests)."""
    if visual == LOST_LEFT:
        return "lost-left"
    if visual == LOST_RIGHT:
        return "lost-right"
    rest, growth = divmod(visual, 3)
    rest, move = divmod(rest, 3)
    position, size = divmod(rest, 3)
    return f"{POSITIONS[position]}/{SIZES[size]}/move-{MOVES[move]}/{GROWTH[growth]}"
