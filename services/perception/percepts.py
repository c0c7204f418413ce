"""The motion-sketch paper's percepts (§4) of the thing pursued and of obstacles, read from the
vision's cues in fractions of the image, so that no body or camera is special."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from schemas.cues import VisionCues
from services.models.motion_basis import FloorNoise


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
    the action) for up to ``obstacle_hold`` decisions, as the paper tracks a detected region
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
