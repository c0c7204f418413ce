"""Synthetic scenes for the vision tests: textures, pasted targets, known motions."""

from __future__ import annotations

import cv2
import numpy as np


def texture(rng: np.random.Generator, height: int, width: int, blur_px: float = 1.2) -> np.ndarray:
    """Random grey texture with structure at a few pixels' scale (like a textured floor)."""
    noise = rng.normal(0.0, 1.0, (height, width)).astype(np.float32)
    smooth = cv2.GaussianBlur(noise, (0, 0), blur_px)
    smooth *= 60.0 / smooth.std()
    return np.clip(smooth + 128.0, 0, 255).astype(np.uint8)


def paste(
    background: np.ndarray, patch: np.ndarray, center_px: tuple[float, float], size_px: int
) -> np.ndarray:
    """Background with ``patch`` resized to ``size_px`` square around ``center_px`` (clipped)."""
    out = background.copy()
    tile = cv2.resize(patch, (size_px, size_px), interpolation=cv2.INTER_AREA)
    x0 = round(center_px[0] - size_px / 2)
    y0 = round(center_px[1] - size_px / 2)
    xs, ys = max(x0, 0), max(y0, 0)
    xe, ye = min(x0 + size_px, out.shape[1]), min(y0 + size_px, out.shape[0])
    if xe > xs and ye > ys:
        out[ys:ye, xs:xe] = tile[ys - y0 : ye - y0, xs - x0 : xe - x0]
    return out
