"""The camera's pinhole geometry and the floor seen through it, so that a brain places what it
sees on the floor. Floor frame: (ahead, left) in metres from the floor point under the lens."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from schemas.commands import CameraInfo

#: Floor points farther than this are too flat in the image to place (a pixel spans > 0.3 m).
MAX_RANGE_M = 3.0
#: Windows whose floor point is farther than this do not say how an action moves the robot:
#: near the horizon a flow error of a pixel is 10 cm (stage 1's top row of windows, 1.1 m
#: ahead, gave a forward drive 0.15 m backwards a frame; the rows below all agreed on 0.027).
MOTION_RANGE_M = 0.7


def pinhole_focal_px(camera: CameraInfo) -> float:
    """The focal length in pixels of a pinhole camera, 0 for other lenses."""
    if not camera.lens_id.startswith("pinhole"):
        return 0.0
    return camera.width_px / 2.0 / math.tan(math.radians(camera.fov_deg) / 2.0)


@dataclass(frozen=True)
class Rigid:
    """A turn by ``angle_rad`` then a shift by ``shift_m``: p ↦ R p + t in the floor frame."""

    angle_rad: float
    shift_m: tuple[float, float]

    @property
    def rotation(self) -> np.ndarray:
        c, s = math.cos(self.angle_rad), math.sin(self.angle_rad)
        return np.array([[c, -s], [s, c]])

    def apply(self, points: np.ndarray) -> np.ndarray:
        """The map applied to (…, 2) points."""
        return np.asarray(points) @ self.rotation.T + np.array(self.shift_m)

    def inverse(self) -> Rigid:
        shift = -self.rotation.T @ np.array(self.shift_m)
        return Rigid(-self.angle_rad, (float(shift[0]), float(shift[1])))

    def then(self, other: Rigid) -> Rigid:
        """This map followed by ``other``."""
        shift = other.apply(np.array(self.shift_m))
        return Rigid(self.angle_rad + other.angle_rad, (float(shift[0]), float(shift[1])))

    def scaled(self, times: float) -> Rigid:
        """The map repeated ``times`` times (a fraction too: small turns compose linearly)."""
        return Rigid(self.angle_rad * times, tuple(np.array(self.shift_m) * times))

    def fixed_point(self) -> np.ndarray | None:
        """The point the map leaves where it is (None for a shift without a turn)."""
        if abs(self.angle_rad) < 1e-3:
            return None
        return np.linalg.solve(np.eye(2) - self.rotation, np.array(self.shift_m))


IDENTITY = Rigid(0.0, (0.0, 0.0))


def rigid_fit(before: np.ndarray, after: np.ndarray) -> Rigid:
    """The least-squares rigid map taking ``before`` to ``after`` (N×2 each, N ≥ 2): the 2-D
    Kabsch solution, the turn from the cross-covariance of the centred points."""
    mb, ma = before.mean(axis=0), after.mean(axis=0)
    b, a = before - mb, after - ma
    angle = math.atan2(float((b[:, 0] * a[:, 1] - b[:, 1] * a[:, 0]).sum()), float((b * a).sum()))
    rigid = Rigid(angle, (0.0, 0.0))
    shift = ma - rigid.apply(mb)
    return Rigid(angle, (float(shift[0]), float(shift[1])))


@dataclass(frozen=True)
class Floor:
    """A pinhole camera ``eye_height_m`` above the floor, looking down by ``pitch_rad``: what
    the brain knows of its own camera (its calibration, not the world's). A pixel where
    something meets the floor back-projects to one floor point."""

    focal_px: float
    centre_px: tuple[float, float]
    size_px: tuple[int, int]
    pitch_rad: float
    eye_height_m: float

    @classmethod
    def of(cls, camera: CameraInfo) -> Floor | None:
        """The camera's floor geometry; None where it is not known (no eye height, or not a
        pinhole lens)."""
        focal = pinhole_focal_px(camera)
        if focal <= 0.0 or camera.eye_height_m <= 0.0:
            return None
        centre = ((camera.width_px - 1) / 2.0, (camera.height_px - 1) / 2.0)
        size = (camera.width_px, camera.height_px)
        return cls(focal, centre, size, camera.pitch_rad, camera.eye_height_m)

    def point(self, pixel: tuple[float, float]) -> np.ndarray | None:
        """The floor point (ahead, left) seen at ``pixel``; None above the horizon or beyond
        :data:`MAX_RANGE_M`."""
        x = (pixel[0] - self.centre_px[0]) / self.focal_px
        y = (pixel[1] - self.centre_px[1]) / self.focal_px
        c, s = math.cos(self.pitch_rad), math.sin(self.pitch_rad)
        down = s + y * c
        if down <= 1e-6:
            return None
        scale = self.eye_height_m / down
        ahead, left = scale * (c - y * s), -scale * x
        if math.hypot(ahead, left) > MAX_RANGE_M:
            return None
        return np.array([ahead, left])

    def pixel(self, point: np.ndarray) -> tuple[float, float] | None:
        """Where the floor point (ahead, left) is in the image; None behind the lens."""
        ahead, left = float(point[0]), float(point[1])
        c, s = math.cos(self.pitch_rad), math.sin(self.pitch_rad)
        h = self.eye_height_m
        z = ahead * c + h * s
        if z <= 1e-6:
            return None
        return (
            self.centre_px[0] - self.focal_px * left / z,
            self.centre_px[1] + self.focal_px * (h * c - ahead * s) / z,
        )

    def in_view(self, point: np.ndarray, margin_px: float = 0.0) -> bool:
        """Whether the floor point shows in the image, ``margin_px`` inside its edges."""
        pixel = self.pixel(point)
        if pixel is None:
            return False
        inside = zip(pixel, self.size_px, strict=True)
        return all(margin_px <= p <= n - 1 - margin_px for p, n in inside)

    def apparent_motion(self, centers_px: np.ndarray, flow_px: np.ndarray) -> Rigid | None:
        """How the floor moves in the floor frame while the flow ``flow_px`` (N×2, one frame)
        is seen at ``centers_px``: the rigid fit of the windows' floor points before and after
        (None with fewer than 3 windows on the floor)."""
        before, after = [], []
        for centre, flow in zip(np.asarray(centers_px), np.asarray(flow_px), strict=True):
            if not np.isfinite(flow).all():
                continue
            p, q = self.point(tuple(centre)), self.point(tuple(centre + flow))
            if p is not None and q is not None and np.hypot(*p) <= MOTION_RANGE_M:
                before.append(p)
                after.append(q)
        if len(before) < 3:
            return None
        return rigid_fit(np.array(before), np.array(after))
