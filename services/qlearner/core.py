"""Stages 2–4 of the motion sketch (seed 001 §4) as plain numpy: percepts, states, Q-learning.

* :func:`target_percept` reads the target's position and size from the vision cues (the
  five-window tracker while it tracks, else the colour blob that (re)starts it), and only
  while its colour blob is in view.
* :func:`obstacle_percept` finds obstacle candidates as the seed does: windows whose observed
  flow differs from the floor flow expected for the action just run (its reconstruction from
  the principal components) by more than that window's floor flow strayed in stage 1, or that
  could not be matched at all (a flat face) where the floor's matched; the connected group of
  such windows nearest the one followed before is the obstacle.
* :class:`Quantiser` maps percepts to the seed's states: 3 positions × 3 sizes × 3 position
  changes × 3 size changes, plus lost-left and lost-right, times the 25 last actions.
* :class:`Shaping` is this project's extension of the seed's reward: a small reward for
  perceived progress (the thing pursued looks nearer and more central).
* :class:`QTable` is one-step Q-learning (eq. 3) with ε-greedy choice, optionally replaying its
  recorded transitions (experience replay, batch sweeps) to propagate the reward faster.
* :func:`action_categories`, :func:`avoidance_action` are §4.3's avoidance by categories of
  (a1, a2); stage 4 is in :mod:`services.qlearner.coordination`.
"""

from __future__ import annotations

import io
import math
from dataclasses import dataclass, field

import numpy as np

from schemas.commands import CameraInfo
from schemas.cues import VisionCues
from services.models.motion_basis import FloorNoise

POSITIONS = ("left", "centre", "right")
SIZES = ("small", "medium", "large")
MOVES = ("left", "none", "right")
GROWTH = ("shrink", "none", "enlarge")
#: The seed's 81 seen sub-states and 2 lost ones.
VISUAL_STATES = len(POSITIONS) * len(SIZES) * len(MOVES) * len(GROWTH) + 2
LOST_LEFT, LOST_RIGHT = VISUAL_STATES - 2, VISUAL_STATES - 1
#: Position × size, and the two lost states: the views the coarse table tells apart.
COARSE_STATES = len(POSITIONS) * len(SIZES) + 2


def coarse_state(visual: int) -> int:
    """The visual sub-state without its changes (and without the last action)."""
    if visual >= LOST_LEFT:
        return COARSE_STATES - 2 + (visual - LOST_LEFT)
    return visual // (len(MOVES) * len(GROWTH))


@dataclass(frozen=True)
class Percept:
    """Where something is in the image, in fractions of the image (0..1), and how big."""

    x_frac: float
    size_frac: float
    touching: bool = False
    cells: frozenset[int] = frozenset()
    """Flow windows it covers (obstacles only)."""
    unseen_for: int = 0
    """Decisions since its windows last stood out (obstacles followed by their flow only)."""


@dataclass(frozen=True)
class PerceptConfig:
    """Thresholds of perception; sizes are fractions of the image, so no body is special."""

    small_below: float = 0.10
    """Target side (sqrt of area) below this fraction of the width is small (far, > ~1.4 m)."""
    large_from: float = 0.25
    """… from this fraction on it is large (near, < ~0.5 m)."""
    touch_area: float = 0.55
    """The target covering this fraction of the image is being touched: the camera cannot see
    the contact itself, and 0.55 is ≤ 5 cm before it (0.93 facing it at contact, 0.62 at
    0.3 rad off; at 0.35 the robot stopped learning 0.1 m short and never learned the rest)."""
    obstacle_small_below: float = 4 / 49
    obstacle_large_from: float = 12 / 49
    """Obstacle sizes as fractions of the flow windows it covers."""
    obstacle_touch: float = 0.5
    min_obstacle_cells: int = 3
    obstacle_hold: int = 4
    """Decisions an obstacle whose windows no longer stand out is followed by their flow."""
    residual_px: float = 1.5
    residual_ratio: float = 0.35
    """A window is a candidate when |observed − expected| > max(residual_px, ratio·|expected|,
    noise_sigmas · its floor noise scale)."""
    noise_sigmas: float = 3.0
    flat_below: float = 1.0
    """An unmatched window this flat (grey-level std) is a surface that is not the floor: the
    floor is textured everywhere (in 300 wander frames, never 3 such windows at once; a box's
    face 0.3–0.5 m ahead gave 4–42)."""
    unmatched_floor: float = 0.15
    """An unmatched window with texture is a candidate only where the floor failed to match in
    fewer than this fraction of stage 1's samples of the action."""
    move_frac: float = 0.03
    grow_ratio: float = 0.08
    """Changes smaller than these (x in width fractions, relative size) are "no change"."""


def pinhole_focal_px(camera: CameraInfo) -> float:
    """The focal length in pixels of a pinhole camera, 0 for other lenses."""
    if not camera.lens_id.startswith("pinhole"):
        return 0.0
    return camera.width_px / 2.0 / math.tan(math.radians(camera.fov_deg) / 2.0)


def target_percept(
    cues: VisionCues,
    width_px: int,
    height_px: int,
    config: PerceptConfig,
    label: str = "target",
    focal_px: float = 0.0,
) -> Percept | None:
    """The target from the tracker when it tracks, else from its blob; None when no blob of
    its colour is in view.

    Why the blob is required: once the target has left the view, the tracker's whole-image
    search can re-find its grey template in the floor's texture. Trusting it, three runs from
    scratch learned on phantom sightings (their lost states got 1–9 visits in ~7000 actions,
    582 in the run that reached the target from 17 of 20 starts) and dithered far away.

    With a pinhole's ``focal_px`` the size is the one the target would have at the centre of
    the view: a pinhole stretches things towards its edges (an area ∝ 1/cos³ of the bearing,
    ×2.8 at 45°), so turning a far target to the edge made it look nearer, and a learned table
    turned it to the edge and back for a whole episode, paid by the progress reward.
    """
    blob = cues.blob(label)
    if blob is None:
        return None
    tracked = next((t for t in cues.targets if t.label == label and not t.lost), None)
    side = float(np.sqrt(blob.area_px))
    x = blob.center_px[0]
    if tracked is not None:
        x, side = tracked.center_px[0], max(side, tracked.size_px)
    area_frac = blob.area_px / (width_px * height_px)
    if focal_px > 0.0:
        side *= math.cos(math.atan((x - width_px / 2.0) / focal_px)) ** 1.5
    return Percept(x / width_px, side / width_px, area_frac >= config.touch_area)


def grid_shape(centers_px: np.ndarray) -> tuple[int, int]:
    """(rows, columns) of a window grid from its centres."""
    return len(np.unique(centers_px[:, 1])), len(np.unique(centers_px[:, 0]))


def candidate_cells(
    flow_px: np.ndarray,
    expected_px: np.ndarray,
    config: PerceptConfig,
    excluded: np.ndarray | None = None,
    noise: FloorNoise | None = None,
    texture: np.ndarray | None = None,
) -> np.ndarray:
    """Boolean per window: flow unlike the floor flow expected for the action, judged against
    how the floor's own flow strayed there (``noise``, when measured), or unmatched where the
    window is flat (``texture``, when measured) or the floor matched."""
    residual = np.linalg.norm(flow_px - expected_px, axis=1)
    limit = np.maximum(
        config.residual_px, config.residual_ratio * np.linalg.norm(expected_px, axis=1)
    )
    unmatched = ~np.isfinite(residual)
    suspect = unmatched.copy()
    if noise is not None:
        limit = np.maximum(limit, config.noise_sigmas * noise.scale_px)
        suspect &= noise.unmatched < config.unmatched_floor
    if texture is not None:
        suspect |= unmatched & (texture < config.flat_below)
    candidate = suspect | (np.nan_to_num(residual) > limit)
    if excluded is not None:
        candidate &= ~excluded
    return candidate


def _components(mask: np.ndarray) -> list[set[int]]:
    """4-connected groups of True cells of a rows×columns grid, as flat indices."""
    rows, cols = mask.shape
    seen: set[int] = set()
    groups = []
    for start in np.flatnonzero(mask):
        if start in seen:
            continue
        group, todo = set(), [int(start)]
        while todo:
            cell = todo.pop()
            if cell in group:
                continue
            group.add(cell)
            r, c = divmod(cell, cols)
            for rr, cc in ((r - 1, c), (r + 1, c), (r, c - 1), (r, c + 1)):
                if 0 <= rr < rows and 0 <= cc < cols and mask[rr, cc]:
                    todo.append(rr * cols + cc)
        seen |= group
        groups.append(group)
    return groups


def obstacle_percept(
    cues: VisionCues,
    expected_px: np.ndarray,
    width_px: int,
    config: PerceptConfig,
    previous: Percept | None = None,
    target_label: str = "target",
    frames: float = 1.0,
    noise: FloorNoise | None = None,
) -> Percept | None:
    """The obstacle candidate region followed from ``previous`` (else the largest), or None.

    Windows on the target's blob are not obstacles: the target is known by its colour. When no
    window stands out, ``previous`` is followed by its windows' flow (``frames`` frame pairs of
    the action) for up to ``obstacle_hold`` decisions, as the seed tracks a detected region
    "until it disappears from the image": a static obstacle's flow differs from the floor's
    only while the robot drives, so it vanished whenever the robot turned.
    """
    centers = np.asarray(cues.flow_centers_px)
    excluded = np.zeros(len(centers), dtype=bool)
    blob = cues.blob(target_label)
    if blob is not None:
        x, y, w, h = blob.bbox_px
        excluded = (
            (centers[:, 0] >= x)
            & (centers[:, 0] < x + w)
            & (centers[:, 1] >= y)
            & (centers[:, 1] < y + h)
        )
    texture = np.asarray(cues.flow_texture_px) if len(cues.flow_texture_px) else None
    mask = candidate_cells(np.asarray(cues.flow_px), expected_px, config, excluded, noise, texture)
    rows, cols = grid_shape(centers)
    groups = [
        g for g in _components(mask.reshape(rows, cols)) if len(g) >= config.min_obstacle_cells
    ]
    if not groups:
        return None if previous is None else _followed(previous, cues, width_px, frames, config)
    if previous is not None and any(previous.cells & g for g in groups):
        chosen = max(groups, key=lambda g: (len(previous.cells & g), len(g)))
    else:
        chosen = max(groups, key=len)
    cells = sorted(chosen)
    fraction = len(cells) / len(centers)
    return Percept(
        float(centers[cells, 0].mean()) / width_px,
        fraction,
        fraction >= config.obstacle_touch,
        frozenset(cells),
    )


def _followed(
    previous: Percept, cues: VisionCues, width_px: int, frames: float, config: PerceptConfig
) -> Percept | None:
    """``previous`` moved by the median flow of its windows; None once it left the image."""
    if previous.unseen_for >= config.obstacle_hold:
        return None
    centers = np.asarray(cues.flow_centers_px)
    cells = sorted(previous.cells)
    flow = np.asarray(cues.flow_px)[cells]
    flow = flow[np.isfinite(flow).all(axis=1)]
    shift = frames * np.median(flow, axis=0) if len(flow) else np.zeros(2)
    moved = centers[cells] + shift
    rows, cols = grid_shape(centers)
    half_cell = (centers.max(axis=0) - centers.min(axis=0)) / (2 * np.array([cols - 1, rows - 1]))
    inside = (
        (moved >= centers.min(axis=0) - half_cell) & (moved <= centers.max(axis=0) + half_cell)
    ).all(axis=1)
    if not inside.any():
        return None
    nearest = np.argmin(((moved[inside, None] - centers[None]) ** 2).sum(axis=2), axis=1)
    return Percept(
        float(moved[inside, 0].mean()) / width_px,
        previous.size_frac,
        previous.touching,
        frozenset(int(c) for c in nearest),
        previous.unseen_for + 1,
    )


@dataclass(frozen=True)
class Shaping:
    """Our extension of the seed's reward (1 at a touch): ``weight · (Φ(now) − Φ(before))``
    between two consecutive sightings, ``−lost_cost`` when it leaves the view, nothing while
    it stays out of view or when it comes back.

    Why: with γ = 0.9 a touch 40 actions away is worth 0.9⁴⁰ ≈ 0.015, less than the noise of
    the coarse states, so far from the target the sparse reward alone ranks no action above
    another. Φ is minus the apparent distance (``distance_k`` / apparent side, capped) minus how
    far off-centre the thing is: every term is what the camera sees, none is ground truth.
    Losing it costs and finding it earns nothing: a reward for finding it made losing it pay,
    and with neither the robot learned to turn the target out of view and back, since the two
    lost states also stand for the many times it is lost right in front of the target.
    """

    weight: float = 0.5
    distance_k: float = 0.2
    """Apparent side × distance: the target's side is ≈ 0.2 of the width at 1 m."""
    cap: float = 3.0
    centre_weight: float = 0.5
    lost_cost: float = 0.3

    def progress(self, before: Percept | None, now: Percept | None, area: bool = False) -> float:
        """The shaping reward of one step; ``area`` when sizes are area fractions (windows)."""
        if before is None:
            return 0.0
        if now is None:
            return -self.lost_cost
        return self.weight * (potential(now, self, area) - potential(before, self, area))


def potential(percept: Percept, shaping: Shaping, area: bool = False) -> float:
    """Φ of a percept: minus its apparent distance and its offset from the image centre."""
    side = float(np.sqrt(percept.size_frac)) if area else percept.size_frac
    distance = min(shaping.distance_k / max(side, 1e-6), shaping.cap)
    return -distance - shaping.centre_weight * abs(percept.x_frac - 0.5)


class Quantiser:
    """Percepts → the seed's visual sub-state (0 … 82); remembers the previous percept."""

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
        """The full state: the seed adds the last action to fight perceptual aliasing."""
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


def action_categories(coefficients: np.ndarray, categories: int = 4, seed: int = 0) -> np.ndarray:
    """k-means of the actions in (a1, a2) (§4.3 (1), Fig. 7b): a category index per action.

    Farthest-point initialisation makes it deterministic; Lloyd iterations until stable.
    """
    points = np.asarray(coefficients, dtype=np.float64)[:, :2]
    rng = np.random.default_rng(seed)
    centres = [points[int(rng.integers(len(points)))]]
    while len(centres) < categories:
        d2 = np.min([((points - c) ** 2).sum(axis=1) for c in centres], axis=0)
        centres.append(points[int(np.argmax(d2))])
    centre = np.array(centres)
    labels = np.full(len(points), -1)
    for _ in range(100):
        new = np.argmin(((points[:, None] - centre[None]) ** 2).sum(axis=2), axis=1)
        if np.array_equal(new, labels):
            break
        labels = new
        centre = np.array(
            [
                points[labels == k].mean(axis=0) if (labels == k).any() else centre[k]
                for k in range(categories)
            ]
        )
    return labels


def avoidance_action(
    track_values: np.ndarray, categories: np.ndarray, rng: np.random.Generator
) -> int:
    """§4.3 (2)–(3): the category Ct of the obstacle-tracking action; outside Ct, the action
    with the smallest obstacle-tracking value (ties at random)."""
    values = np.asarray(track_values)
    best = np.flatnonzero(values >= values.max() - 1e-12)
    tracking = int(rng.choice(best))
    others = np.flatnonzero(categories != categories[tracking])
    lowest = others[values[others] <= values[others].min() + 1e-12]
    return int(rng.choice(lowest))
