"""Synthetic scenes for the vision tests: textures, pasted targets, known motions."""

from __future__ import annotations

import cv2
import numpy as np

from schemas.commands import CameraInfo, RobotDescription
from schemas.sensors import CameraImage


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


def robot_description(
    body_kind: str = "mobile", width_px: int = 160, height_px: int = 120
) -> RobotDescription:
    """Robot ``r1`` with a pinhole camera of the given size and no primitives."""
    return RobotDescription(
        robot="r1",
        spec_name="test",
        body_kind=body_kind,
        joint_count=0,
        height_m=0.3,
        camera=CameraInfo(
            width_px=width_px, height_px=height_px, lens_id="pinhole", fov_deg=60, period_s=0.1
        ),
        primitives=[],
    )


def camera_frame(
    rgb: np.ndarray, index: int, command_seq: int = 0, placed: bool = False
) -> CameraImage:
    """Frame ``index`` of ``r1``'s camera showing ``rgb``, stamped 0.1 s a frame."""
    return CameraImage(
        robot="r1",
        frame_index=index,
        command_seq=command_seq,
        placed=placed,
        lens_id="pinhole",
        image=rgb,
        stamp_s=0.1 * index,
    )


def textured_scene(
    rng: np.random.Generator, dx: int, dy: int, ball_px: tuple[int, int]
) -> np.ndarray:
    """A textured view shifted by (dx, dy) px with an orange ball at ``ball_px``."""
    gray = texture(rng, 160, 200)
    rgb = np.ascontiguousarray(np.repeat(gray[20 - dy : 140 - dy, 20 - dx : 180 - dx, None], 3, 2))
    cv2.circle(rgb, ball_px, 6, (255, 120, 0), -1)
    return rgb
