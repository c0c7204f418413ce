"""The motion sketch's Q-table (motion-sketch paper §4, eq. 3), the visual states it is indexed
by, and its codec: the qlearner learns it and the model store keeps it."""

from __future__ import annotations

import io
from dataclasses import dataclass, field

import numpy as np

POSITIONS = ("left", "centre", "right")
SIZES = ("small", "medium", "large")
MOVES = ("left", "none", "right")
GROWTH = ("shrink", "none", "enlarge")
#: The paper's 81 seen sub-states and 2 lost ones.
VISUAL_STATES = len(POSITIONS) * len(SIZES) * len(MOVES) * len(GROWTH) + 2
LOST_LEFT, LOST_RIGHT = VISUAL_STATES - 2, VISUAL_STATES - 1
#: Position × size, and the two lost states: the views the coarse table tells apart.
COARSE_STATES = len(POSITIONS) * len(SIZES) + 2


def coarse_state(visual: int) -> int:
    """The visual sub-state without its changes (and without the last action)."""
    if visual >= LOST_LEFT:
        return COARSE_STATES - 2 + (visual - LOST_LEFT)
    return visual // (len(MOVES) * len(GROWTH))


@dataclass
class QTable:
    """Tabular one-step Q-learning over (visual sub-state, last action) × action.

    A coarse table over position × size alone (:func:`coarse_state`) learns from the same
    transitions; an action tried fewer than ``min_visits`` times in the full state takes its
    coarse value. Why: the changes and the last action multiply the views by 9 × 25, so the
    few thousand actions of a 10-minute budget try most full states' actions a few times at
    most. The agent learns with ``min_visits`` 5 (the last action in the state keeps a search
    turning one way) and runs the learned policy on the coarse table alone: on one learned
    table the full values reached the target from 14 of 20 unseen starts, the coarse table
    from 19 of 20; acting on the coarse table while learning gave a table that reached 12.
    """

    actions: int
    gamma: float = 0.9
    alpha: float = 0.5
    min_visits: int = 5
    q: np.ndarray = field(init=False)
    visits: np.ndarray = field(init=False)
    coarse_q: np.ndarray = field(init=False)
    coarse_visits: np.ndarray = field(init=False)
    transitions: list[tuple[int, int, float, int, bool]] = field(default_factory=list)

    def __post_init__(self) -> None:
        self.q = np.zeros((VISUAL_STATES * self.actions, self.actions))
        self.visits = np.zeros_like(self.q, dtype=np.int64)
        self.coarse_q = np.zeros((COARSE_STATES, self.actions))
        self.coarse_visits = np.zeros_like(self.coarse_q, dtype=np.int64)
        self._coarse = np.array([coarse_state(v) for v in range(VISUAL_STATES)])

    def coarse(self, s: np.ndarray | int) -> np.ndarray:
        """The coarse state of full states."""
        return self._coarse[np.asarray(s) // self.actions]

    def state(self, visual: int, last_action: int) -> int:
        """The full state: the paper adds the last action to fight perceptual aliasing."""
        return visual * self.actions + last_action

    def _apply(self, s: int, a: int, reward: float, s_next: int, terminal: bool) -> None:
        """Eq. (3): Q(s,a) ← (1−α) Q(s,a) + α (r + γ max_a' Q(s',a')); no bootstrap at the end;
        the same on the coarse table."""
        for q, here, there in (
            (self.q, s, s_next),
            (self.coarse_q, int(self.coarse(s)), int(self.coarse(s_next))),
        ):
            target = reward if terminal else reward + self.gamma * float(q[there].max())
            q[here, a] += self.alpha * (target - q[here, a])

    def update(self, s: int, a: int, reward: float, s_next: int, terminal: bool) -> None:
        self._apply(s, a, reward, s_next, terminal)
        self.visits[s, a] += 1
        self.coarse_visits[self.coarse(s), a] += 1

    def learn(self, s: int, a: int, reward: float, s_next: int, terminal: bool) -> None:
        """Update and remember the transition for replay."""
        self.update(s, a, reward, s_next, terminal)
        self.transitions.append((s, a, reward, s_next, terminal))

    def replay(self, sweeps: int) -> None:
        """Batch sweeps over every recorded transition (experience replay): each visited
        (s, a) becomes the mean of its samples' r + γ max_a' Q(s', a'), one bootstrap step
        per sweep. Why a mean: α = 0.5 applied sample by sample leaves each value to its
        last two or three samples, so replaying in any order forgets most of the experience.
        The bootstrap's max runs over the actions tried in s' (on the coarse table, over those
        tried ``min_visits`` times, where any was): far from the target, where few episodes
        go, values from one or two samples won the max, raised every value that led there
        and taught the robot to back away from a far target; with it, the tables learned in
        process for seeds 0 and 1 reached all of 20 development starts.
        """
        if not self.transitions:
            return
        s, a, reward, s_next, terminal = (np.array(c) for c in zip(*self.transitions, strict=True))
        for q, here, there, least in (
            (self.q, s, s_next, 1),
            (self.coarse_q, self.coarse(s), self.coarse(s_next), self.min_visits),
        ):
            flat = here * self.actions + a
            count = np.bincount(flat, minlength=q.size)
            seen = count > 0
            trusted = _trusted(count.reshape(q.shape), least)
            for _ in range(sweeps):
                best = np.where(trusted, q, -np.inf).max(axis=1)
                best = np.where(np.isfinite(best), best, 0.0)
                target = reward + self.gamma * np.where(terminal, 0.0, best[there])
                total = np.bincount(flat, weights=target, minlength=q.size)
                q.reshape(-1)[seen] = total[seen] / count[seen]  # a view: q is contiguous

    def values(self, s: int, coarse_only: bool = False) -> np.ndarray:
        """Q(s, ·), each action's coarse value where the full state has too few tries of it
        (or everywhere when ``coarse_only``)."""
        coarse = self.coarse_q[self.coarse(s)]
        if coarse_only:
            return coarse
        return np.where(self.visits[s] >= self.min_visits, self.q[s], coarse)

    def greedy(self, s: int, rng: np.random.Generator, coarse_only: bool = False) -> int:
        """Eq. (4), ties broken at random; on the coarse table only among the actions tried
        at least ``min_visits`` times there (when any was). Why: the largest of 25 values
        favours the luckiest rarely tried one, and far from the target, where few episodes
        go, one learned table drove straight back on a single sample worth 0.85 against
        0.78 from 133 samples of the action it had learned."""
        values = self.values(s, coarse_only)
        if coarse_only:
            trusted = _trusted(self.coarse_visits[self.coarse(s)], self.min_visits)
            values = np.where(trusted, values, -np.inf)
        best = np.flatnonzero(values >= values.max() - 1e-12)
        return int(rng.choice(best))

    def choose(
        self, s: int, epsilon: float, rng: np.random.Generator, coarse_only: bool = False
    ) -> int:
        """ε-greedy."""
        if rng.random() < epsilon:
            return int(rng.integers(self.actions))
        return self.greedy(s, rng, coarse_only)

    def to_bytes(self) -> bytes:
        """The values, counts and recorded transitions (the replay sweeps all of them, so a
        reloaded table learns on as the one saved would), compressed: most states are never
        visited, and the table is saved after every learning episode."""
        buffer = io.BytesIO()
        # (s, a, reward, s', terminal) rows; float64 holds the indices exactly
        rows = np.array(self.transitions, dtype=np.float64).reshape(-1, 5)
        np.savez_compressed(
            buffer,
            q=self.q,
            visits=self.visits,
            coarse_q=self.coarse_q,
            coarse_visits=self.coarse_visits,
            gamma=self.gamma,
            alpha=self.alpha,
            min_visits=self.min_visits,
            transitions=rows,
        )
        return buffer.getvalue()

    @classmethod
    def from_bytes(cls, payload: bytes, actions: int | None = None) -> QTable:
        """The table :meth:`to_bytes` wrote; ValueError when its arrays do not have the shapes
        of one table (of ``actions`` actions, when given), so a wrong table is refused on load
        instead of failing every decision."""
        with np.load(io.BytesIO(payload), allow_pickle=False) as data:
            arrays = {name: data[name] for name in ("q", "visits", "coarse_q", "coarse_visits")}
            gamma, alpha = float(data["gamma"]), float(data["alpha"])
            min_visits = int(data["min_visits"])
            rows = data["transitions"] if "transitions" in data.files else np.zeros((0, 5))
        q = arrays["q"]
        if q.ndim != 2 or q.shape[1] < 1:
            raise ValueError(f"Q-table q has shape {q.shape}, not states × actions")
        found = q.shape[1]
        if actions is not None and found != actions:
            raise ValueError(f"Q-table has {found} actions, expected {actions}")
        table = cls(actions=found, gamma=gamma, alpha=alpha, min_visits=min_visits)
        for name, array in arrays.items():
            expected = getattr(table, name).shape
            if array.shape != expected:
                raise ValueError(f"Q-table {name} has shape {array.shape}, not {expected}")
            setattr(table, name, array)
        if rows.ndim != 2 or rows.shape[1] != 5:
            raise ValueError(f"Q-table transitions have shape {rows.shape}, not N × 5")
        table.transitions = [(int(s), int(a), float(r), int(n), bool(t)) for s, a, r, n, t in rows]
        return table


def _trusted(count: np.ndarray, least: int) -> np.ndarray:
    """Per state (the last axis: actions), the actions tried at least ``least`` times, or,
    where none was, those tried at all: the values a bootstrap or a greedy choice may take
    their maximum over."""
    trusted = count >= least
    return np.where(trusted.any(axis=-1, keepdims=True), trusted, count > 0)
