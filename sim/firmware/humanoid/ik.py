"""Analytic inverse kinematics of a 6-joint leg (hip yaw, roll, pitch; knee; ankle pitch, roll).

Frame: x forward, y left, z up, in the pelvis frame with the origin at the hip joint (where the
three hip axes meet). Pitch joints turn about +y, so a positive hip pitch swings the foot back
and a positive knee bends it. The ankle point is where the two ankle axes meet.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

LEG_JOINTS = ("hip_yaw", "hip_roll", "hip_pitch", "knee", "ankle_pitch", "ankle_roll")


@dataclass(frozen=True)
class LegGeometry:
    """Lengths of the two leg links, from the hip joint to the knee and the knee to the ankle."""

    thigh_m: float
    shank_m: float

    @property
    def length_m(self) -> float:
        """Hip-to-ankle distance with the knee straight."""
        return self.thigh_m + self.shank_m


def leg_ik(
    leg: LegGeometry,
    ankle_in_hip_m: tuple[float, float, float],
    foot_yaw_rad: float,
    foot_pitch_rad: float = 0.0,
) -> tuple[float, float, float, float, float, float]:
    """Joint angles that put the ankle at ``ankle_in_hip_m`` with the sole yawed by
    ``foot_yaw_rad``, level across, and pitched by ``foot_pitch_rad`` (+ toe down).

    A target beyond reach is pulled in to a slightly bent knee, so the leg never locks straight
    (a straight knee is a singularity where position control chatters).
    """
    x, y, z = ankle_in_hip_m
    reach = math.sqrt(x * x + y * y + z * z)
    reach_max = 0.995 * leg.length_m
    if reach > reach_max:
        x, y, z, reach = (
            x * reach_max / reach,
            y * reach_max / reach,
            z * reach_max / reach,
            reach_max,
        )
    t1, t2 = leg.thigh_m, leg.shank_m
    cos_knee = (reach * reach - t1 * t1 - t2 * t2) / (2.0 * t1 * t2)
    knee = math.acos(max(-1.0, min(1.0, cos_knee)))
    if foot_pitch_rad != 0.0:
        return _pitched_leg_ik(leg, (x, y, z), knee, foot_yaw_rad, foot_pitch_rad)
    cos_yaw, sin_yaw = math.cos(foot_yaw_rad), math.sin(foot_yaw_rad)
    # Target in the frame that follows the hip yaw joint.
    xr = cos_yaw * x + sin_yaw * y
    yr = -sin_yaw * x + cos_yaw * y
    roll = math.atan2(yr, -z)
    z_leg = math.hypot(yr, z)
    toward_ankle = math.atan2(-xr, z_leg)
    offset = math.atan2(t2 * math.sin(knee), t1 + t2 * math.cos(knee))
    hip_pitch = toward_ankle - offset
    return (foot_yaw_rad, roll, hip_pitch, knee, -(hip_pitch + knee), -roll)


def _pitched_leg_ik(
    leg: LegGeometry,
    ankle_in_hip_m: tuple[float, float, float],
    knee: float,
    foot_yaw_rad: float,
    foot_pitch_rad: float,
) -> tuple[float, float, float, float, float, float]:
    """``leg_ik`` for a pitched sole: solved from the foot up, since with the sole pitched the
    hip yaw differs from the foot's (the hip roll tilts the pitch axes)."""
    foot = _rz(foot_yaw_rad) @ _ry(foot_pitch_rad)
    hip_from_ankle = foot.T @ -np.asarray(ankle_in_hip_m)  # in the foot's frame
    ankle_roll = math.atan2(hip_from_ankle[1], hip_from_ankle[2])
    along = math.hypot(hip_from_ankle[1], hip_from_ankle[2])
    t1, t2 = leg.thigh_m, leg.shank_m
    ankle_pitch = math.atan2(-hip_from_ankle[0], along) - math.atan2(
        t1 * math.sin(knee), t1 * math.cos(knee) + t2
    )
    thigh = foot @ _rx(-ankle_roll) @ _ry(-(knee + ankle_pitch))  # = Rz(yaw) Rx(roll) Ry(pitch)
    yaw = math.atan2(-thigh[0, 1], thigh[1, 1])
    roll = math.atan2(thigh[2, 1], math.hypot(thigh[0, 1], thigh[1, 1]))
    hip_pitch = math.atan2(-thigh[2, 0], thigh[2, 2])
    return (yaw, roll, hip_pitch, knee, ankle_pitch, ankle_roll)


def _rx(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def _ry(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def _rz(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def foot_rotation(angles_rad: tuple[float, ...] | np.ndarray) -> np.ndarray:
    """The sole's orientation in the hip frame for the six leg angles."""
    yaw, roll, hip_pitch, knee, ankle_pitch, ankle_roll = (float(a) for a in angles_rad)
    return _rz(yaw) @ _rx(roll) @ _ry(hip_pitch + knee + ankle_pitch) @ _rx(ankle_roll)


def leg_fk(leg: LegGeometry, angles_rad: tuple[float, ...] | np.ndarray) -> np.ndarray:
    """Ankle position in the hip frame for the six leg angles (the inverse of ``leg_ik``)."""
    yaw, roll, hip_pitch, knee = (float(a) for a in angles_rad[:4])
    x_leg = -leg.thigh_m * math.sin(hip_pitch) - leg.shank_m * math.sin(hip_pitch + knee)
    z_leg = -leg.thigh_m * math.cos(hip_pitch) - leg.shank_m * math.cos(hip_pitch + knee)
    y_r = -z_leg * math.sin(roll)
    z_r = z_leg * math.cos(roll)
    return np.array(
        [
            math.cos(yaw) * x_leg - math.sin(yaw) * y_r,
            math.sin(yaw) * x_leg + math.cos(yaw) * y_r,
            z_r,
        ]
    )
