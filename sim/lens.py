"""Lens models and the warp from one wide pinhole render to a robot's lens.

Camera frame (OpenCV): x right, y down, z forward. A model maps the angle θ off the optical
axis to an image radius r: pinhole r = f·tan θ, equidistant fish-eye r = f·θ, stereographic
semi-fish-eye r = 2f·tan(θ/2) (milder: between the two). ``f`` follows from the horizontal
field of view and the width. Pixel (i, j) has its centre at u = i, v = j.

pybullet's renderer is a pinhole, so a fish-eye image is made by rendering one pinhole image
that covers the lens's rays (up to :data:`MAX_RENDER_HALF_ANGLE_RAD` off-axis per axis; rays
beyond come out black, like a fish-eye's dark rim) and resampling it with ``cv2.remap`` through
maps computed once.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Literal

import cv2
import numpy as np

LensModel = Literal["pinhole", "equidistant", "stereographic"]

#: Widest half-angle per axis a single pinhole render is asked to cover (tan 70° ≈ 2.7).
MAX_RENDER_HALF_ANGLE_RAD = math.radians(70.0)


def radius_per_f(model: LensModel, theta_rad: np.ndarray | float) -> np.ndarray:
    """r / f for off-axis angle θ."""
    theta = np.asarray(theta_rad, dtype=np.float64)
    if model == "pinhole":
        return np.tan(theta)
    if model == "equidistant":
        return theta
    return 2.0 * np.tan(theta / 2.0)


def theta_of_radius(model: LensModel, r_per_f: np.ndarray | float) -> np.ndarray:
    """Inverse of :func:`radius_per_f`."""
    rho = np.asarray(r_per_f, dtype=np.float64)
    if model == "pinhole":
        return np.arctan(rho)
    if model == "equidistant":
        return rho
    return 2.0 * np.arctan(rho / 2.0)


@dataclass(frozen=True)
class Lens:
    """A lens model at a resolution; ``fov_deg`` is the full horizontal field."""

    model: LensModel
    fov_deg: float
    width_px: int
    height_px: int

    @property
    def f_px(self) -> float:
        """Focal length in pixels: the horizontal half-field lands on the image's side edge."""
        half = math.radians(self.fov_deg) / 2.0
        return (self.width_px / 2.0) / float(radius_per_f(self.model, half))

    @property
    def centre_px(self) -> tuple[float, float]:
        """Principal point (u, v)."""
        return ((self.width_px - 1) / 2.0, (self.height_px - 1) / 2.0)

    def project(self, point_in_camera: np.ndarray) -> np.ndarray | None:
        """Pixel (u, v) of a point in the camera frame, or None when the lens cannot see it."""
        x, y, z = (float(c) for c in point_in_camera)
        theta = math.atan2(math.hypot(x, y), z)
        if self.model == "pinhole" and theta >= math.pi / 2:
            return None
        if self.model == "stereographic" and theta >= math.pi * 0.95:
            return None
        r = self.f_px * float(radius_per_f(self.model, theta))
        phi = math.atan2(y, x)
        cx, cy = self.centre_px
        return np.array([cx + r * math.cos(phi), cy + r * math.sin(phi)])

    def rays(self) -> np.ndarray:
        """Unit ray (H×W×3, camera frame) through the centre of every pixel."""
        cx, cy = self.centre_px
        u, v = np.meshgrid(np.arange(self.width_px), np.arange(self.height_px))
        du, dv = u - cx, v - cy
        theta = theta_of_radius(self.model, np.hypot(du, dv) / self.f_px)
        phi = np.arctan2(dv, du)
        s = np.sin(theta)
        return np.stack([s * np.cos(phi), s * np.sin(phi), np.cos(theta)], axis=-1)

    def diagonal_field_deg(self) -> float:
        """Full field of view across the image diagonal."""
        half_diag = math.hypot(self.width_px / 2.0, self.height_px / 2.0)
        return 2.0 * math.degrees(float(theta_of_radius(self.model, half_diag / self.f_px)))


@dataclass(frozen=True)
class PinholeRender:
    """The pinhole image to ask the renderer for: size and half-fields (as tangents)."""

    width_px: int
    height_px: int
    tan_half_x: float
    tan_half_y: float

    @property
    def fov_y_deg(self) -> float:
        """Vertical field, as pybullet's projection matrix wants it."""
        return 2.0 * math.degrees(math.atan(self.tan_half_y))

    @property
    def aspect(self) -> float:
        """Width / height of the field (pybullet's ``aspect``)."""
        return self.tan_half_x / self.tan_half_y


@dataclass
class Warp:
    """One pinhole render plus the remap that turns it into the lens's image."""

    lens: Lens
    render_scale: float = 0.75
    render: PinholeRender = field(init=False)
    _maps: tuple[np.ndarray, np.ndarray] | None = field(init=False, default=None)

    def __post_init__(self) -> None:
        lens = self.lens
        if lens.model == "pinhole":
            half_x = (lens.width_px / 2.0) / lens.f_px
            half_y = (lens.height_px / 2.0) / lens.f_px
            self.render = PinholeRender(lens.width_px, lens.height_px, half_x, half_y)
            return
        rays = lens.rays()
        cap = math.tan(MAX_RENDER_HALF_ANGLE_RAD)
        ahead = rays[..., 2] > 1e-6
        tx = np.where(ahead, np.abs(rays[..., 0]) / np.maximum(rays[..., 2], 1e-6), np.inf)
        ty = np.where(ahead, np.abs(rays[..., 1]) / np.maximum(rays[..., 2], 1e-6), np.inf)
        half_x = float(min(tx.max(), cap))
        half_y = float(min(ty.max(), cap))
        f_render = self.render_scale * lens.f_px
        self.render = PinholeRender(
            max(8, math.ceil(2 * f_render * half_x)),
            max(8, math.ceil(2 * f_render * half_y)),
            half_x,
            half_y,
        )
        r = self.render
        with np.errstate(divide="ignore", invalid="ignore"):
            map_x = (rays[..., 0] / rays[..., 2] / half_x + 1.0) / 2.0 * r.width_px - 0.5
            map_y = (rays[..., 1] / rays[..., 2] / half_y + 1.0) / 2.0 * r.height_px - 0.5
        outside = ~ahead | (tx > half_x) | (ty > half_y)
        map_x[outside] = -10.0
        map_y[outside] = -10.0
        self._maps = cv2.convertMaps(
            map_x.astype(np.float32), map_y.astype(np.float32), cv2.CV_16SC2
        )

    def apply(self, rendered_rgb: np.ndarray) -> np.ndarray:
        """The lens's image from the pinhole render (the render itself for a pinhole lens)."""
        if self._maps is None:
            return rendered_rgb
        return cv2.remap(
            rendered_rgb,
            self._maps[0],
            self._maps[1],
            cv2.INTER_LINEAR,
            borderMode=cv2.BORDER_CONSTANT,
            borderValue=(0, 0, 0),
        )
