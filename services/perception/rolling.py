"""A rolling ball in a robot's own frames: its image velocity, where it was a moment earlier and
when and where its centre reached an image row, all read off the frames' ball centres."""

from __future__ import annotations

import numpy as np


def image_velocity(times_s: np.ndarray, centres_px: np.ndarray) -> np.ndarray:
    """(N, 2) px/s of the centres from consecutive frames: each frame's backward difference, the
    first frame's forward one (zeros for a single frame)."""
    t = np.asarray(times_s, dtype=np.float64).ravel()
    c = np.asarray(centres_px, dtype=np.float64).reshape(-1, 2)
    if len(t) < 2:
        return np.zeros_like(c)
    step = np.diff(c, axis=0) / np.diff(t)[:, None]
    return np.vstack([step[:1], step])


def frame_at(times_s: np.ndarray, t_s: float) -> int:
    """Index of the frame nearest to ``t_s``."""
    return int(np.argmin(np.abs(np.asarray(times_s, dtype=np.float64) - t_s)))


def row_crossing(
    times_s: np.ndarray, centres_px: np.ndarray, row_px: float
) -> tuple[float, float] | None:
    """The time and image u at which the centre first reached ``row_px`` (image v growing
    towards the feet), interpolated between the two frames around it; None if it never did."""
    t = np.asarray(times_s, dtype=np.float64).ravel()
    c = np.asarray(centres_px, dtype=np.float64).reshape(-1, 2)
    reached = np.flatnonzero(c[:, 1] >= row_px)
    if not len(reached) or reached[0] == 0:
        return None  # never there, or there from the first frame on (no approach seen)
    i = int(reached[0])
    (u0, v0), (u1, v1) = c[i - 1], c[i]
    share = (row_px - v0) / (v1 - v0)
    return float(t[i - 1] + share * (t[i] - t[i - 1])), float(u0 + share * (u1 - u0))
