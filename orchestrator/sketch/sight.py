"""Whether an obstacle lay in the robot's camera view (experimenter side).

Ground truth, for metrics only (contract 1): no brain reads it. Why it is measured: most
coordination collisions are with the crossing shuttle, and on a collision course a mover
crossing at 0.15 m/s stays about atan(0.15 / 0.18) ≈ 40° or more off the heading of a robot
driving at 0.18 m/s, beyond the flow windows (±33°) and often beyond the 90° image. Counting
the collisions whose obstacle had been in view less than ``REACT_S`` when it hit tells the
avoidance that failed from the one that never had a chance.

An obstacle is in view when the bounding box of its eight corners, projected through the
robot's lens from where its camera is, overlaps the image: no occlusion, and corners behind
the camera are left out (a box right beside the camera may count as out of view).
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numpy as np

from schemas.referee import BodyPose
from sim.lens import Lens
from sim.spec import RobotSpec
from sim.world import WorldSpec

#: Less time than this in view before the first contact (two decisions of 0.3 s) leaves no
#: time to turn away: such a collision counts as unseen.
REACT_S = 0.6

Sample = tuple[float, dict[str, BodyPose]]
"""Sim time and the referee's poses by body name then."""


def camera_mount_m(spec: RobotSpec) -> tuple[float, float]:
    """Where the camera sits from the body's origin, (ahead, up), along its chain of mounts.

    Only offsets are summed, so the mounts must not turn the camera's frame (true of every
    spec here: a camera's pitch is its own ``rpy_rad``)."""
    parents = {joint.child: joint for joint in spec.joints}
    ahead, up = spec.camera.xyz_m[0], spec.camera.xyz_m[2]
    link = spec.camera.link
    while link in parents:
        joint = parents[link]
        if any(abs(a) > 1e-9 for a in joint.rpy_rad):
            raise ValueError(f"joint {joint.name} turns the camera's mount")
        ahead, up = ahead + joint.xyz_m[0], up + joint.xyz_m[2]
        link = joint.parent
    return ahead, up


@dataclass(frozen=True)
class Sight:
    """The camera's mount, pitch and lens, and the obstacles' sizes."""

    ahead_m: float
    up_m: float
    pitch_rad: float
    """Positive: tilted down."""
    lens: Lens
    sizes_m: dict[str, tuple[float, float, float]]
    """Obstacle name → its box's size (x, y, height), standing on the floor."""

    @classmethod
    def of(cls, robot: RobotSpec, world: WorldSpec) -> Sight:
        camera = robot.camera
        return cls(
            *camera_mount_m(robot),
            camera.rpy_rad[1],
            Lens(camera.lens, camera.fov_deg, camera.width_px, camera.height_px),
            {o.name: o.size_m for o in world.obstacles},
        )

    def _in_camera(self, robot: BodyPose, x: float, y: float, z: float) -> np.ndarray:
        """A world point in the camera frame (x right, y down, z forward)."""
        c, s = math.cos(robot.yaw_rad), math.sin(robot.yaw_rad)
        dx = x - (robot.x_m + self.ahead_m * c)
        dy = y - (robot.y_m + self.ahead_m * s)
        ahead, left, up = dx * c + dy * s, -dx * s + dy * c, z - (robot.z_m + self.up_m)
        cp, sp = math.cos(self.pitch_rad), math.sin(self.pitch_rad)
        return np.array([-left, -ahead * sp - up * cp, ahead * cp - up * sp])

    def in_view(self, robot: BodyPose, obstacle: BodyPose) -> bool:
        """Whether the box of the obstacle's projected corners overlaps the robot's image."""
        sx, sy, height = self.sizes_m[obstacle.name]
        c, s = math.cos(obstacle.yaw_rad), math.sin(obstacle.yaw_rad)
        pixels = []
        for i, j, z in itertools.product((-0.5, 0.5), (-0.5, 0.5), (0.0, height)):
            x = obstacle.x_m + i * sx * c - j * sy * s
            y = obstacle.y_m + i * sx * s + j * sy * c
            point = self._in_camera(robot, x, y, z)
            pixel = self.lens.project(point) if point[2] > 0.0 else None
            if pixel is not None:
                pixels.append(pixel)
        if not pixels:
            return False
        low, high = np.min(pixels, axis=0), np.max(pixels, axis=0)
        size = (self.lens.width_px - 1, self.lens.height_px - 1)
        return bool((high >= 0.0).all() and (low <= np.array(size)).all())

    def warning_s(
        self, samples: list[Sample], robot: str, obstacle: str, contact_s: float
    ) -> float:
        """How long ``obstacle`` had been in ``robot``'s view without a break up to
        ``contact_s`` (samples in time order); 0 when the last sample before contact had it
        out of view. Walks back from the contact, so only the samples that decide it are
        projected (episodes record poses all along, and most have no collision)."""
        since = None
        for t, poses in reversed(samples):
            if t > contact_s or robot not in poses or obstacle not in poses:
                continue
            if not self.in_view(poses[robot], poses[obstacle]):
                break
            since = t
        return 0.0 if since is None else contact_s - since
