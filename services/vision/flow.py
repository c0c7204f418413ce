"""Block-matching optic flow as the motion-sketch paper's motion estimation processor computes it
(§3 (B)).

Each window is a ``window``×``window`` reference block of the previous frame, matched by the
minimum sum of absolute differences (SAD) over ``search``×``search`` candidate positions of the
next frame: the paper's D[i, j], 0 ≤ i, j ≤ 15 for the defaults, i.e. displacements −8..+7 px.

Why it is laid out this way: the per-window reference (one ``cv2.matchTemplate`` per window)
pays Python and call overhead per window, and numpy per-shift loops pay it per shift. Here all
windows are matched in a handful of whole-array calls: the search regions are gathered with one
``np.take`` into an (R, R, N) array with the window index innermost, so for every reference pixel
(k, l) the candidate pixels of all windows and all shifts form one strided view; that view is
copied into a (K·L, S·S·N) matrix, the reference pixels are tiled to the same shape with
``cv2.repeat``, and one ``cv2.absdiff`` plus one ``cv2.reduce`` give every D[i, j] of every window.
Index arrays and buffers depend only on the frame size, the centres and the sizes, so they are
built once and cached (large fresh allocations cost page faults on every frame).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import cv2
import numpy as np

#: SAD given to candidate positions whose block leaves the image; larger than any real SAD.
_INVALID_SAD = np.int32(1 << 28)

#: Default threshold of match distinctness, in grey levels per pixel of the window (see
#: :func:`match_blocks`).
MIN_CONTRAST_PER_PX = 2.0


@dataclass(frozen=True)
class BlockMatch:
    """Every window's flow and how trustworthy its match is."""

    flow_px: np.ndarray
    """N×2 (dx, dy) in pixels; NaN rows where the match is ambiguous."""
    best_sad_per_px: np.ndarray
    """N minimum SAD divided by the window's pixel count (grey levels): low means a good match."""
    contrast_per_px: np.ndarray
    """N: how much worse the best match outside the winner's 3×3 neighbourhood is, per pixel."""


class _Matcher:
    """Index arrays and work buffers for one frame size, centre set and window/search size.

    Not re-entrant: the buffers are shared by calls with the same key (one vision process runs
    one frame at a time).
    """

    def __init__(self, shape: tuple[int, int], centers: bytes, window: int, search: int) -> None:
        height, width = shape
        xy = np.frombuffer(centers, dtype=np.int64).reshape(-1, 2).astype(np.intp)
        n = len(xy)
        half_search = search // 2
        region = window + search - 1
        ref_x0 = xy[:, 0] - window // 2
        ref_y0 = xy[:, 1] - window // 2
        outside = (ref_x0 < 0) | (ref_y0 < 0) | (ref_x0 + window > width)
        outside |= ref_y0 + window > height
        if outside.any():
            bad = xy[np.flatnonzero(outside)[0]]
            raise ValueError(
                f"window of {window} px around centre ({bad[0]}, {bad[1]}) leaves the "
                f"{width}×{height} frame"
            )
        k = np.arange(window)
        # Reference pixels, (K·L, N): row k·L + l holds pixel (k, l) of every window.
        self.ref_index = (
            (ref_y0[None, None, :] + k[:, None, None]) * width
            + ref_x0[None, None, :]
            + k[None, :, None]
        ).reshape(window * window, n)
        # Search regions, (R, R, N), clipped to the frame (clipped candidates are masked).
        r = np.arange(region)
        rows = np.clip(ref_y0[None, :] - half_search + r[:, None], 0, height - 1)
        cols = np.clip(ref_x0[None, :] - half_search + r[:, None], 0, width - 1)
        self.region_index = rows[:, None, :] * width + cols[None, :, :]
        # Candidate (i, j) of window n is valid when its whole block lies in the frame.
        d = np.arange(search) - half_search
        valid_y = (ref_y0[None, :] + d[:, None] >= 0) & (
            ref_y0[None, :] + d[:, None] + window <= height
        )
        valid_x = (ref_x0[None, :] + d[:, None] >= 0) & (
            ref_x0[None, :] + d[:, None] + window <= width
        )
        valid = valid_y[:, None, :] & valid_x[None, :, :]
        self.penalty = np.where(valid, 0, _INVALID_SAD).astype(np.int32).reshape(-1, n).T.copy()
        # near_best[b] penalises the 3×3 neighbourhood of candidate b, to find the runner-up.
        i, j = np.divmod(np.arange(search * search), search)
        near = (np.abs(i[:, None] - i[None, :]) <= 1) & (np.abs(j[:, None] - j[None, :]) <= 1)
        self.near_best = np.where(near, _INVALID_SAD, 0).astype(np.int32)
        self.row_starts = np.arange(n) * search * search
        self.steps = np.array([-1, -search, 1, search])
        self.window, self.search, self.n = window, search, n
        self.regions = np.empty((region, region, n), dtype=np.uint8)
        self.refs = np.empty((window * window, n), dtype=np.uint8)
        # candidates[k, l, i, j·N + n] = regions[k + i, l + j, n]: a view, no copy.
        self.candidates_view = np.lib.stride_tricks.as_strided(
            self.regions,
            shape=(window, window, search, search * n),
            strides=(region * n, n, region * n, 1),
            writeable=False,
        )
        self.candidates = np.empty((window, window, search, search * n), dtype=np.uint8)
        self.diffs = np.empty((window * window, search * search * n), dtype=np.uint8)
        self.sums = np.empty((1, search * search * n), dtype=np.int32)
        self.sad = np.empty((n, search * search), dtype=np.int32)
        self.work = np.empty_like(self.sad)

    def sad_table(self, prev: np.ndarray, curr: np.ndarray) -> np.ndarray:
        """D[n, i·S + j] for every window n and candidate (i, j), invalid positions penalised."""
        np.take(prev.reshape(-1), self.ref_index, out=self.refs)
        np.take(curr.reshape(-1), self.region_index, out=self.regions)
        np.copyto(self.candidates, self.candidates_view)
        cv2.repeat(self.refs, 1, self.search * self.search, dst=self.diffs)
        cv2.absdiff(
            self.candidates.reshape(self.window * self.window, -1), self.diffs, dst=self.diffs
        )
        cv2.reduce(self.diffs, 0, cv2.REDUCE_SUM, dst=self.sums, dtype=cv2.CV_32S)
        np.add(self.sums.reshape(-1, self.n).T, self.penalty, out=self.sad)
        return self.sad


@lru_cache(maxsize=16)
def _matcher(shape: tuple[int, int], centers: bytes, window: int, search: int) -> _Matcher:
    return _Matcher(shape, centers, window, search)


def _check_frames(prev: np.ndarray, curr: np.ndarray) -> None:
    for name, frame in (("prev", prev), ("curr", curr)):
        if not isinstance(frame, np.ndarray) or frame.dtype != np.uint8 or frame.ndim != 2:
            got = getattr(frame, "dtype", type(frame).__name__), getattr(frame, "shape", None)
            raise ValueError(f"{name} must be a 2-D uint8 grayscale frame, got {got}")
        if frame.size == 0:
            raise ValueError(f"{name} is empty")
    if prev.shape != curr.shape:
        raise ValueError(f"frames differ in size: {prev.shape} and {curr.shape}")


def _equiangular(left: np.ndarray, centre: np.ndarray, right: np.ndarray) -> np.ndarray:
    """Sub-pixel offset of a V-shaped SAD minimum (better than a parabola for SAD)."""
    rise = (np.maximum(left, right) - centre).astype(np.float64)
    with np.errstate(divide="ignore", invalid="ignore"):
        offset = 0.5 * (left - right) / rise
    return np.where(rise > 0, np.clip(offset, -0.5, 0.5), 0.0)


def match_blocks(
    prev: np.ndarray,
    curr: np.ndarray,
    centers: np.ndarray,
    window: int = 8,
    search: int = 16,
    *,
    subpixel: bool = False,
    min_contrast_per_px: float = MIN_CONTRAST_PER_PX,
) -> BlockMatch:
    """Match every window of ``prev`` in ``curr``; see :func:`block_matching_flow`.

    A window is ambiguous, and its flow NaN, when the best candidate outside the winner's 3×3
    neighbourhood is less than ``min_contrast_per_px`` grey levels per pixel worse than the
    winner: flat texture, an edge (aperture problem) or a repetitive pattern.
    """
    _check_frames(prev, curr)
    if window < 1 or search < 3:
        raise ValueError(f"window {window} must be ≥ 1 and search {search} ≥ 3")
    xy = np.asarray(centers, dtype=np.float64)
    if xy.ndim != 2 or xy.shape[1] != 2 or not np.isfinite(xy).all():
        raise ValueError(f"centers must be a finite N×2 array of (x, y), got {xy.shape}")
    if len(xy) == 0:
        empty = np.empty((0,), dtype=np.float64)
        return BlockMatch(np.empty((0, 2)), empty, empty)
    key = np.rint(xy).astype(np.int64).tobytes()
    matcher = _matcher(prev.shape, key, window, search)
    sad = matcher.sad_table(np.ascontiguousarray(prev), np.ascontiguousarray(curr))
    best = sad.argmin(axis=1)
    flat = matcher.row_starts + best
    best_sad = sad.take(flat)
    second = np.add(sad, matcher.near_best[best], out=matcher.work).min(axis=1)
    pixels = float(window * window)
    contrast = (second - best_sad) / pixels
    bi, bj = np.divmod(best, search)
    flow = np.stack([bj, bi], axis=1).astype(np.float64) - search // 2
    if subpixel:
        # Neighbours left, up, right, down of each minimum; the frame's or the table's edge
        # (index clipped to the minimum itself, or a penalised SAD) means no refinement.
        near = sad.take(
            np.clip(
                flat[:, None] + matcher.steps,
                matcher.row_starts[:, None],
                matcher.row_starts[:, None] + search * search - 1,
            )
        )
        inside = np.stack([bj, bi], axis=1) % (search - 1) != 0
        inside &= (near[:, :2] < _INVALID_SAD) & (near[:, 2:] < _INVALID_SAD)
        offset = _equiangular(near[:, :2], best_sad[:, None], near[:, 2:])
        flow += np.where(inside, offset, 0.0)
    ambiguous = ~(contrast >= min_contrast_per_px) | (best_sad >= _INVALID_SAD)
    flow[ambiguous] = np.nan
    return BlockMatch(flow, best_sad / pixels, contrast)


def block_matching_flow(
    prev: np.ndarray,
    curr: np.ndarray,
    centers: np.ndarray,
    window: int = 8,
    search: int = 16,
    *,
    subpixel: bool = False,
    min_contrast_per_px: float = MIN_CONTRAST_PER_PX,
) -> np.ndarray:
    """Flow (dx, dy) in pixels of each window, N×2: where the content around each centre moved.

    ``prev`` and ``curr`` are uint8 grayscale frames of one size; ``centers`` is N×2 (x, y)
    window centres (rounded to whole pixels). Candidate displacements are
    ``-search // 2 .. search - 1 - search // 2`` on each axis (−8..+7 px by default). Ambiguous
    windows (flat texture, see :func:`match_blocks`) are NaN rows, not guesses. ``subpixel``
    refines each minimum by an equiangular fit to its neighbours.
    """
    return match_blocks(
        prev,
        curr,
        centers,
        window,
        search,
        subpixel=subpixel,
        min_contrast_per_px=min_contrast_per_px,
    ).flow_px


def window_texture(gray: np.ndarray, centers: np.ndarray, window: int = 8) -> np.ndarray:
    """Grey-level standard deviation of each ``window``×``window`` block around ``centers``
    (the blocks :func:`match_blocks` matches): 0 on a flat surface.

    Why: a window can fail to match because its surface has no texture (a box's face seen
    close) or because its texture defeats the matcher (the far floor's fine grain, or a quick
    turn carrying it out of reach); only the first is a surface that is not the floor.
    """
    if gray.ndim != 2:
        raise ValueError(f"needs a grayscale frame, got {gray.shape}")
    corner = np.rint(np.asarray(centers, dtype=np.float64)).astype(np.intp) - window // 2
    offsets = np.arange(window)
    rows = corner[:, 1, None, None] + offsets[None, :, None]
    cols = corner[:, 0, None, None] + offsets[None, None, :]
    return gray[rows, cols].reshape(len(corner), -1).std(axis=1)


def grid_centers(
    width_px: int, height_px: int, columns: int, rows: int, margin_px: int
) -> np.ndarray:
    """Window centres (x, y) of a ``columns``×``rows`` grid spread evenly inside the frame.

    ``margin_px`` keeps every window and its search area inside the frame where the frame is
    large enough (half the window plus half the search range is the natural margin).
    """
    if columns < 1 or rows < 1:
        raise ValueError(f"grid {columns}×{rows} must have at least one window")
    x = np.linspace(margin_px, width_px - 1 - margin_px, columns)
    y = np.linspace(margin_px, height_px - 1 - margin_px, rows)
    gx, gy = np.meshgrid(x, y)
    return np.rint(np.stack([gx.ravel(), gy.ravel()], axis=1))
