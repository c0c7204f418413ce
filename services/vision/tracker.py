"""The object tracker of the motion-sketch paper (the motion-sketch paper §4.2, Fig. 6).

Five tracking windows fixed together (four around the centre and one on it) follow the target by
block matching from frame to frame, at the resolution (1, 1/2 or 1/4) where the target spans
about ``level_size_px`` pixels, so the same 8×8 windows and ±7 px search fit a near, large target
and a far, small one. The median of the windows that still match gives the motion, so two
occluded windows do not drag the target away. The target's template (its appearance when it was
given) is then matched at a few scales around the new position: that measures the size, which
picks the resolution, and cancels the drift that frame-to-frame matching accumulates. When too
few windows match, the template is searched over the whole image at every scale.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from schemas.cues import TrackedTarget
from services.vision.flow import match_blocks

LEVELS = 3

#: Window offsets around the target's centre, in units of a quarter of its size (Fig. 6 (b)).
_LAYOUT = np.array([[-1.0, -1.0], [1.0, -1.0], [-1.0, 1.0], [1.0, 1.0], [0.0, 0.0]])


@dataclass(frozen=True)
class TrackerConfig:
    """Sizes and thresholds of the tracker; pixel sizes are at full resolution unless noted."""

    window_px: int = 8
    search_px: int = 16
    level_size_px: float = 32.0
    """A target larger than this (×2 per level) is tracked at the next coarser resolution."""
    min_windows: int = 3
    """Windows that must agree on the motion, of five."""
    max_sad_per_px: float = 25.0
    """A window matching worse than this (grey levels per pixel) is occluded or off target."""
    agree_px: float = 1.5
    """A window's flow this close (at its level) to the median agrees with it."""
    min_score: float = 0.5
    """Normalised correlation the template needs to update the size while tracking."""
    refind_score: float = 0.75
    """Normalised correlation the template needs to re-find a lost target."""
    min_size_px: float = 8.0
    min_template_std: float = 4.0
    """A template flatter than this (grey levels) cannot be correlated: size and re-finding
    then come from whoever started the tracker (the colour blob)."""


def _pyramid(gray: np.ndarray) -> list[np.ndarray]:
    levels = [gray]
    for _ in range(LEVELS - 1):
        levels.append(cv2.pyrDown(levels[-1]))
    return levels


class FiveWindowTracker:
    """Follows one target given once by its position and size; reports position, size, level."""

    def __init__(self, label: str, config: TrackerConfig | None = None) -> None:
        self.label = label
        self.config = config or TrackerConfig()
        self.center_px = np.zeros(2)
        self.size_px = 0.0
        self.level = 0
        self.lost = True
        self._template: np.ndarray | None = None
        self._textured = False
        self._prev: list[np.ndarray] | None = None

    @property
    def started(self) -> bool:
        """True once a target has been given."""
        return self._template is not None

    def start(self, gray: np.ndarray, center_px: tuple[float, float], size_px: float) -> None:
        """Take the target's appearance: the square of side ``size_px`` around ``center_px``."""
        size = max(float(size_px), self.config.min_size_px)
        half = size / 2.0
        x0, y0 = round(center_px[0] - half), round(center_px[1] - half)
        x1, y1 = round(center_px[0] + half), round(center_px[1] + half)
        height, width = gray.shape
        if x0 < 0 or y0 < 0 or x1 > width or y1 > height:
            raise ValueError(f"target square ({x0}, {y0})–({x1}, {y1}) leaves the frame")
        self._template = gray[y0:y1, x0:x1].copy()
        self._textured = float(self._template.std()) >= self.config.min_template_std
        self.center_px = np.array(center_px, dtype=np.float64)
        self.size_px = size
        self.level = self._level_for(size, None)
        self.lost = False
        self._prev = _pyramid(gray)

    def update(self, gray: np.ndarray) -> TrackedTarget:
        """Follow the target into ``gray`` (uint8, same size as the start frame)."""
        if self._template is None:
            raise RuntimeError("tracker has no target: call start() first")
        curr = _pyramid(gray)
        if not self.lost and self._prev is not None and self._follow(self._prev, curr):
            self._measure_size(curr)
        else:
            self._search_whole(curr)
        self._prev = curr
        return self.report()

    def report(self) -> TrackedTarget:
        """The current estimate as a bus part."""
        if self.lost:
            return TrackedTarget(label=self.label, lost=True, resolution_level=self.level)
        return TrackedTarget(
            label=self.label,
            lost=False,
            center_px=(float(self.center_px[0]), float(self.center_px[1])),
            size_px=float(self.size_px),
            resolution_level=self.level,
        )

    def _level_for(self, size_px: float, current: int | None) -> int:
        """Coarsest needed level, with 15 % hysteresis around the switch sizes."""
        wanted = 0
        while wanted < LEVELS - 1 and size_px > self.config.level_size_px * 2**wanted:
            wanted += 1
        if current is None or wanted == current:
            return wanted
        bound = self.config.level_size_px * 2 ** min(wanted, current)
        margin = 1.15 if wanted > current else 1 / 1.15
        return wanted if (size_px > bound * margin) == (wanted > current) else current

    def _follow(self, prev: list[np.ndarray], curr: list[np.ndarray]) -> bool:
        """Move the centre by the median flow of the agreeing windows; False when too few."""
        cfg = self.config
        scale = 2.0**self.level
        frame = prev[self.level]
        quarter = self.size_px / 4.0 / scale
        centers = self.center_px / scale + _LAYOUT * quarter
        half = cfg.window_px / 2.0
        height, width = frame.shape
        inside = (
            (centers[:, 0] >= half)
            & (centers[:, 1] >= half)
            & (centers[:, 0] + half <= width - 1)
            & (centers[:, 1] + half <= height - 1)
        )
        if inside.sum() < cfg.min_windows:
            return False
        match = match_blocks(
            frame,
            curr[self.level],
            centers[inside],
            cfg.window_px,
            cfg.search_px,
            subpixel=True,
        )
        ok = np.isfinite(match.flow_px[:, 0]) & (match.best_sad_per_px <= cfg.max_sad_per_px)
        flows = match.flow_px[ok]
        if len(flows) < cfg.min_windows:
            return False
        median = np.median(flows, axis=0)
        agree = np.linalg.norm(flows - median, axis=1) <= cfg.agree_px
        if agree.sum() < cfg.min_windows:
            return False
        self.center_px = self.center_px + np.median(flows[agree], axis=0) * scale
        return True

    def _scaled_template(self, size_px: float, level: int) -> np.ndarray:
        assert self._template is not None
        side = max(4, round(size_px / 2.0**level))
        return cv2.resize(self._template, (side, side), interpolation=cv2.INTER_AREA)

    def _measure_size(self, curr: list[np.ndarray]) -> None:
        """Match the template at five scales near the centre; keep the best if it is good."""
        if not self._textured:
            return
        cfg = self.config
        scale = 2.0**self.level
        image = curr[self.level]
        best: tuple[float, np.ndarray, float] | None = None
        for factor in (0.87, 0.93, 1.0, 1.07, 1.15):
            size = self.size_px * factor
            tpl = self._scaled_template(size, self.level)
            side = tpl.shape[0]
            reach = side // 2 + 3
            cx, cy = self.center_px / scale
            x0, y0 = round(cx - side / 2) - reach, round(cy - side / 2) - reach
            x0c, y0c = max(x0, 0), max(y0, 0)
            x1 = min(x0 + side + 2 * reach, image.shape[1])
            y1 = min(y0 + side + 2 * reach, image.shape[0])
            if x1 - x0c < side or y1 - y0c < side:
                continue
            scores = cv2.matchTemplate(image[y0c:y1, x0c:x1], tpl, cv2.TM_CCOEFF_NORMED)
            _, score, _, loc = cv2.minMaxLoc(scores)
            if best is None or score > best[0]:
                centre = (np.array([x0c + loc[0], y0c + loc[1]]) + side / 2.0) * scale
                best = (score, centre, size)
        if best is not None and best[0] >= cfg.min_score:
            self.center_px = best[1]
            self.size_px = best[2]
            self.level = self._level_for(self.size_px, self.level)

    def _search_whole(self, curr: list[np.ndarray]) -> None:
        """Look for the template over the whole image at every size it may have."""
        cfg = self.config
        if not self._textured:
            self.lost = True
            return
        height, width = curr[0].shape
        best: tuple[float, np.ndarray, float] | None = None
        size = cfg.min_size_px
        while size <= min(height, width):
            level = self._level_for(size, None)
            tpl = self._scaled_template(size, level)
            image = curr[level]
            if tpl.shape[0] <= min(image.shape):
                scores = cv2.matchTemplate(image, tpl, cv2.TM_CCOEFF_NORMED)
                _, score, _, loc = cv2.minMaxLoc(scores)
                if best is None or score > best[0]:
                    centre = (np.array(loc, dtype=np.float64) + tpl.shape[0] / 2.0) * 2.0**level
                    best = (score, centre, size)
            size *= 1.15
        self.lost = best is None or best[0] < cfg.refind_score
        if best is not None and not self.lost:
            self.center_px, self.size_px = best[1], best[2]
            self.level = self._level_for(self.size_px, None)
