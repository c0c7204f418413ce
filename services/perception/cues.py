"""Where a humanoid sees the ball, the receiver and its own body, from the vision's cues: the
image positions that both its babbling and its approach measure flows between."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from schemas.cues import VisionCues

#: A blob that moved less than this over a walking primitive stayed put.
STATIC_PX = 1.5
#: Cell size of the own-body map; a receiver blob this near an own cell is the robot itself.
OWN_PX = 3.0
#: An own cell is sighted after this share of the walking primitives at least: own knees are in
#: view after every one, a partner standing still far ahead only in a few episodes.
OWN_MIN_SHARE = 0.2
OWN_STATIC_FRACTION = 0.9
#: A receiver-coloured blob this close above the row of a ball at the robot's foot, or below
#: it, is the robot's own leg: a partner's knee lies that low in the image only at its feet.
FEET_MARGIN_PX = 3.0
PARTNER_LABELS = ("knee",)
"""What the partner is in a humanoid's view in the pass: its knees."""


def ball_px(cues: VisionCues) -> np.ndarray | None:
    """The ball's centre in the image, if seen."""
    blob = cues.blob("ball")
    return None if blob is None else np.array(blob.center_px, dtype=np.float64)


def receiver_blobs_px(
    cues: VisionCues, labels: Sequence[str], height_px: float
) -> list[tuple[float, float]]:
    """Centres of the receiver-coloured blobs of the first label seen, edge blobs left out.

    Blobs that touch the image's top or bottom edge are not the receiver: white above the walls
    and the robot's own legs at the bottom of its view have the pole's colour.
    """
    for label in labels:
        found = [
            b.center_px
            for b in cues.blobs
            if b.label == label and b.bbox_px[1] > 0 and b.bbox_px[1] + b.bbox_px[3] < height_px
        ]
        if found:
            return found
    return []


def _near(point: tuple[float, float], points: np.ndarray, radius_px: float) -> bool:
    return bool(len(points)) and bool(
        (np.linalg.norm(points - np.asarray(point), axis=1) <= radius_px).any()
    )


@dataclass(frozen=True)
class OwnBody:
    """Where a robot sees itself, so that its own legs are never taken for the partner: the
    cells of its knees (:func:`own_body_px`) and the row at and below which any blob is its own
    leg (just above where it sees a ball at its foot; none while it has no kicking position)."""

    knees_px: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    feet_row_px: float = math.inf

    def has(self, centre_px: tuple[float, float]) -> bool:
        """Whether a receiver-coloured blob at ``centre_px`` is the robot itself."""
        knees = np.asarray(self.knees_px).reshape(-1, 2)
        return centre_px[1] >= self.feet_row_px or _near(centre_px, knees, OWN_PX)


def receiver_px(
    cues: VisionCues,
    labels: Sequence[str],
    height_px: float,
    own: OwnBody | None = None,
) -> np.ndarray | None:
    """The receiver's centre: the mean of its blobs (both knees), leaving out the robot's own
    body (``own``: learned while babbling and calibrating)."""
    own = own or OwnBody()
    found = [c for c in receiver_blobs_px(cues, labels, height_px) if not own.has(c)]
    return np.mean(np.array(found, dtype=np.float64), axis=0) if found else None


def static_blobs_px(
    before: list[tuple[float, float]], after: list[tuple[float, float]]
) -> list[tuple[float, float]]:
    """Blobs of ``after`` that a primitive left where they were in ``before``."""
    earlier = np.array(before, dtype=np.float64).reshape(-1, 2)
    return [c for c in after if _near(c, earlier, STATIC_PX)]


def own_body_px(centres_px: np.ndarray, static: np.ndarray, primitives: int) -> np.ndarray:
    """Cells where receiver-coloured blobs (almost) never move while the robot walks: its own
    knees in its view. The partner far ahead stays put under a short forward step, but not
    under turns and side steps, so a cell counts only when nearly every sighting was static and
    it was sighted after a good share of the ``primitives`` walked."""
    if not len(centres_px):
        return np.zeros((0, 2))
    cells = np.round(np.asarray(centres_px) / OWN_PX) * OWN_PX
    unique, index = np.unique(cells, axis=0, return_inverse=True)
    seen = np.bincount(index.ravel(), minlength=len(unique))
    stayed = np.bincount(index.ravel(), weights=np.asarray(static, float), minlength=len(unique))
    own = (seen >= OWN_MIN_SHARE * primitives) & (stayed >= OWN_STATIC_FRACTION * seen)
    return unique[own]
