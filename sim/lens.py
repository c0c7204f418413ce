"""Lens models and the warp from one wide pinhole render to a robot's lens.

Camera frame (OpenCV): x right, y down, z forward. A model maps the angle θ off the optical
axis to an image radius r: pinhole r = f·tan θ, equidistant fish-eye r = f·θ, stereographic
semi-fish-eye r = 2f·tan(θ/2) (milder: between the two). ``f`` follows from the horizontal
field of view and the width. Pixel (i, j) has its centre at u = i, v = j.

pybullet's renderer is a pinhole, so a fish-eye image is made by rendering pinhole images that
cover the lens's rays (up to :data:`MAX_RENDER_HALF_ANGLE_RAD` off-axis per axis; rays beyond
come out black, like a fish-eye's dark rim) and resampling them with ``cv2.remap`` through maps
computed once (:class:`Warp`).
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


def yaw_rotation(yaw_rad: float) -> np.ndarray:
    """camera_from_view of a view turned by ``yaw_rad`` about the camera's y axis (+: right)."""
    c, s = math.cos(yaw_rad), math.sin(yaw_rad)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


@dataclass(frozen=True)
class PinholeView:
    """One pinhole image to ask the renderer for: size, direction and field (as tangents).

    ``tan_x`` and ``tan_y`` are the image's edges in the view's own frame (y down, so
    ``tan_y[0]`` is the top edge); the field may be off-centre.
    """

    width_px: int
    height_px: int
    camera_from_view: np.ndarray
    tan_x: tuple[float, float]
    tan_y: tuple[float, float]

    def frustum(self, near_m: float) -> tuple[float, float, float, float]:
        """(left, right, bottom, top) at the near plane, as OpenGL (y up) wants them."""
        (x0, x1), (y0, y1) = self.tan_x, self.tan_y
        return x0 * near_m, x1 * near_m, -y1 * near_m, -y0 * near_m


@dataclass
class Warp:
    """Pinhole renders plus the remap that turns them into the lens's image.

    A fish-eye is covered by ``views_across`` renders turned side by side across its horizontal
    field: each ray is rendered by the view whose axis is nearest, so none is rendered far off
    its view's axis, where a pinhole spends most of its pixels (one 140° render needs about
    three times the pixels of three narrower ones at the same central sharpness). The renders
    are laid side by side in one atlas image that a single ``cv2.remap`` resamples.
    """

    lens: Lens
    render_scale: float = 0.75
    views_across: int = 1
    views: list[PinholeView] = field(init=False)
    _maps: tuple[np.ndarray, np.ndarray] | None = field(init=False, default=None)
    _atlas: np.ndarray = field(init=False)

    def __post_init__(self) -> None:
        lens = self.lens
        if lens.model == "pinhole":
            half_x = (lens.width_px / 2.0) / lens.f_px
            half_y = (lens.height_px / 2.0) / lens.f_px
            self.views = [
                PinholeView(
                    lens.width_px, lens.height_px, np.eye(3), (-half_x, half_x), (-half_y, half_y)
                )
            ]
            return
        rays = lens.rays()
        cap = math.tan(MAX_RENDER_HALF_ANGLE_RAD)
        ahead = rays[..., 2] > 1e-6
        with np.errstate(divide="ignore", invalid="ignore"):
            seen = ahead & (np.abs(rays[..., 0] / rays[..., 2]) <= cap)
            seen &= np.abs(rays[..., 1] / rays[..., 2]) <= cap
        spacing_rad = math.radians(lens.fov_deg) / self.views_across
        turns = [
            yaw_rotation((k - (self.views_across - 1) / 2.0) * spacing_rad)
            for k in range(self.views_across)
        ]
        nearest = np.argmax(rays @ np.stack([t[:, 2] for t in turns], axis=1), axis=-1)
        f_render = self.render_scale * lens.f_px
        margin = 1.5 / f_render  # bilinear samples stay inside their own view
        map_x = np.full(seen.shape, -10.0, dtype=np.float32)
        map_y = np.full(seen.shape, -10.0, dtype=np.float32)
        self.views = []
        offset_px = 0
        for k, camera_from_view in enumerate(turns):
            mine = seen & (nearest == k)
            if not mine.any():
                continue
            in_view = rays[mine] @ camera_from_view  # its rays in the view's frame, z > 0
            tx, ty = in_view[:, 0] / in_view[:, 2], in_view[:, 1] / in_view[:, 2]
            width = math.ceil(f_render * (tx.max() - tx.min() + 2 * margin))
            height = math.ceil(f_render * (ty.max() - ty.min() + 2 * margin))
            x0, y0 = tx.min() - margin, ty.min() - margin
            self.views.append(
                PinholeView(
                    width,
                    height,
                    camera_from_view,
                    (x0, x0 + width / f_render),
                    (y0, y0 + height / f_render),
                )
            )
            map_x[mine] = offset_px + (tx - x0) * f_render - 0.5
            map_y[mine] = (ty - y0) * f_render - 0.5
            offset_px += width
        height = max(v.height_px for v in self.views)
        self._atlas = np.zeros((height, offset_px, 3), dtype=np.uint8)
        self._maps = cv2.convertMaps(map_x, map_y, cv2.CV_16SC2)

    def apply(self, rendered_rgb: list[np.ndarray]) -> np.ndarray:
        """The lens's image from one render per view (RGB or RGBA, in :attr:`views` order)."""
        if self._maps is None:
            return np.ascontiguousarray(rendered_rgb[0][..., :3])
        offset_px = 0
        for view, image in zip(self.views, rendered_rgb, strict=True):
            self._atlas[: view.height_px, offset_px : offset_px + view.width_px] = image[..., :3]
            offset_px += view.width_px
        return cv2.remap(
            self._atlas,
            self._maps[0],
            self._maps[1],
            cv2.INTER_LINEAR,
            borderMode=cv2.BORDER_CONSTANT,
            borderValue=(0, 0, 0),
        )
