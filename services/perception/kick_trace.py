"""The kicked ball's trace in the robot's own view, with the kick's self-motion taken out.

The trace starts where the ball is first seen and adds, frame by frame, the ball blob's
compensated motion: its image motion minus the flow of the static scene that the robot learned
for the running primitive (the vision subtracts it), so the swing of the robot's own head
does not bend the trace (pass paper, the discussion of self-motion compensation). Each point
keeps its frame's sim time, so the trace also tells how long the ball took to get somewhere:
the kick's pace as the robot sees it.
"""

from __future__ import annotations

import numpy as np

from schemas.cues import VisionCues

MOVED_PX = 2.0
"""How far from where it lay the ball must be seen before it counts as rolling."""


class KickTrace:
    """Ball positions a frame apart: compensated (``points_px``) and as seen (``seen_px``)."""

    def __init__(self, label: str = "ball") -> None:
        self.label = label
        self.points: list[np.ndarray] = []
        self.seen: list[np.ndarray] = []
        self.stamps: list[float] = []

    def add(self, cues: VisionCues) -> None:
        """One frame: the ball's own motion extends the trace; a frame without it adds nothing."""
        blob = cues.blob(self.label)
        if blob is None:
            return
        here = np.array(blob.center_px, dtype=np.float64)
        if not self.points:
            self.points.append(here)
        elif blob.compensated_flow_px is not None:
            self.points.append(self.points[-1] + np.array(blob.compensated_flow_px))
        else:  # seen again after a gap: nothing to add its motion to
            self.points.append(here)
        self.seen.append(here)
        self.stamps.append(cues.stamp_s)

    @property
    def points_px(self) -> np.ndarray:
        """The compensated trace, T×2."""
        return np.array(self.points).reshape(-1, 2)

    @property
    def seen_px(self) -> np.ndarray:
        """The ball's image centres as seen, T×2 (the self-motion left in)."""
        return np.array(self.seen).reshape(-1, 2)

    def rolling_s(self, row_px: float) -> float | None:
        """Sim seconds from the ball's start (its first point ``MOVED_PX`` from where it lay) to
        the trace's reaching image row ``row_px``; while it never reached the row, the time it
        was watched rolling (the pace was slower than that); None if it never rolled."""
        points, stamps = self.points_px, np.asarray(self.stamps)
        moved = np.flatnonzero(np.linalg.norm(points - points[:1], axis=1) >= MOVED_PX)
        if not len(moved):
            return None
        points, stamps = points[int(moved[0]) - 1 :], stamps[int(moved[0]) - 1 :]
        reached = _reaching(points, row_px)
        if reached is None:
            return float(stamps[-1] - stamps[0])
        i, f = reached
        return float(stamps[i - 1] + f * (stamps[i] - stamps[i - 1]) - stamps[0])

    def crossing(self, row_px: float) -> np.ndarray | None:
        """Where the trace reaches image row ``row_px`` (a pole's base): interpolated between the
        two points either side, else extrapolated along the last stretch that moved towards
        it; None when the ball never moved towards the row."""
        points = self.points_px
        if len(points) < 2:
            return None
        reached = _reaching(points, row_px)
        if reached is not None:
            i, f = reached
            return np.asarray(points[i - 1] + f * (points[i] - points[i - 1]))
        start, end = points[0], points[-1]
        step = end[1] - start[1]
        if step == 0.0 or np.sign(step) != np.sign(row_px - start[1]):
            return None
        return np.asarray(start + (row_px - start[1]) / step * (end - start))


def _reaching(points: np.ndarray, row_px: float) -> tuple[int, float] | None:
    """The first point ``i`` at or past image row ``row_px`` and how far between points i − 1
    and i the row lies (0–1); None when the trace never gets there."""
    side = np.sign(points[:, 1] - row_px)
    for i in range(1, len(points)):
        if side[i] == 0 or side[i] != side[i - 1]:
            a, b = points[i - 1, 1], points[i, 1]
            return i, 0.0 if b == a else float((row_px - a) / (b - a))
    return None
