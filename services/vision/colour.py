"""Colour cues: HSV thresholds per label, connected components, one Blob per object.

Colour ranges are data (:data:`DEFAULT_COLOURS`, overridable from the service settings) so a
new object or a differently lit world changes a table, not code. Segmentation is per pixel, so
the lens warp only changes a blob's shape; a partly hidden object is still found from the part
that shows (its centre is that part's centroid).
"""

from __future__ import annotations

import cv2
import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from schemas.cues import Blob


class HsvRange(BaseModel):
    """One box in OpenCV's HSV space (hue 0–179, saturation and value 0–255), inclusive."""

    model_config = ConfigDict(frozen=True, extra="forbid")

    low: tuple[int, int, int]
    high: tuple[int, int, int]


class ColourClass(BaseModel):
    """A labelled object colour: the union of its ranges, and how many such objects to report."""

    model_config = ConfigDict(frozen=True, extra="forbid")

    label: str
    ranges: list[HsvRange] = Field(min_length=1)
    max_count: int = Field(default=1, ge=1, description="Largest blobs kept, e.g. 2 knees.")
    min_area_px: float = Field(default=4.0, ge=1.0)


def _r(low: tuple[int, int, int], high: tuple[int, int, int]) -> HsvRange:
    return HsvRange(low=low, high=high)


#: Colours of the world's objects; the sim's materials must agree with these.
DEFAULT_COLOURS: tuple[ColourClass, ...] = (
    ColourClass(label="ball", ranges=[_r((5, 120, 90), (20, 255, 255))]),
    # 4 knees: the partner's two and the robot's own two at the bottom of its view.
    ColourClass(label="knee", ranges=[_r((24, 110, 90), (36, 255, 255))], max_count=4),
    ColourClass(label="pole", ranges=[_r((55, 120, 50), (80, 255, 255))]),
    ColourClass(label="target", ranges=[_r((100, 120, 60), (125, 255, 255))]),
    ColourClass(
        label="obstacle",
        # Magenta, and the motion sketch's red boxes (hue wraps at 180).
        ranges=[
            _r((140, 100, 60), (170, 255, 255)),
            _r((0, 150, 60), (4, 255, 255)),
            _r((174, 150, 60), (179, 255, 255)),
        ],
        max_count=8,
    ),
)

_CLOSE = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (3, 3))


def detect_blobs(
    hsv: np.ndarray, colours: tuple[ColourClass, ...] | list[ColourClass]
) -> list[Blob]:
    """Blobs of every colour class in an H×W×3 uint8 HSV image, largest first per label.

    A 3×3 closing joins a blob split by a thin occluder or noise; components smaller than a
    class's ``min_area_px`` are noise. An absent object yields no blob.
    """
    blobs: list[Blob] = []
    for colour in colours:
        mask: np.ndarray = np.zeros(hsv.shape[:2], dtype=np.uint8)
        for box in colour.ranges:
            mask = cv2.bitwise_or(mask, cv2.inRange(hsv, box.low, box.high))
        mask = cv2.morphologyEx(mask, cv2.MORPH_CLOSE, _CLOSE)
        _, _, stats, centroids = cv2.connectedComponentsWithStats(mask, connectivity=8)
        order = np.argsort(-stats[1:, cv2.CC_STAT_AREA]) + 1
        kept = [i for i in order if stats[i, cv2.CC_STAT_AREA] >= colour.min_area_px]
        for i in kept[: colour.max_count]:
            x, y, w, h, area = (int(v) for v in stats[i])
            blobs.append(
                Blob(
                    label=colour.label,
                    center_px=(float(centroids[i, 0]), float(centroids[i, 1])),
                    area_px=float(area),
                    bbox_px=(x, y, w, h),
                )
            )
    return blobs
