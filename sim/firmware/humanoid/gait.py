"""Phase-based motion plans for a biped: foot trajectories and a LIPM centre-of-mass path.

A motion (a walking step, a kick's weight shift, a trap) is a list of phases. In each phase at
most one foot moves to a new pose on the floor, and the zero-moment point (ZMP) moves linearly to
a target, so single support holds it on the support foot and double support carries it across.
The centre of mass follows from the linear inverted pendulum (p = c − c''/ω²), solved in one
batch so that the body starts and ends every motion at rest: one primitive has the same effect
whatever ran before it, which is what a learner fitting maps to primitives needs.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

GRAVITY_M_S2 = 9.81
LEFT, RIGHT, BOTH = 0, 1, 2
"""Foot indices, left first as in the proprioception message; BOTH for double support."""


@dataclass(frozen=True)
class FootPose:
    """A foot on (or above) the floor in the plan frame: ankle point over the floor, sole yaw,
    and the sole's pitch (+ toe down) for a foot in the air."""

    x_m: float
    y_m: float
    yaw_rad: float
    z_m: float = 0.0
    pitch_rad: float = 0.0

    def array(self) -> np.ndarray:
        """x, y, z, yaw, pitch: a row of ``Plan.feet``."""
        return np.array([self.x_m, self.y_m, self.z_m, self.yaw_rad, self.pitch_rad])


@dataclass(frozen=True)
class Phase:
    """One stretch of a motion: which foot moves where, and where the ZMP goes meanwhile."""

    duration_s: float
    zmp_end_m: tuple[float, float]
    foot: int | None = None
    target: FootPose | None = None
    lift_m: float = 0.0
    pelvis_drop_m: float = 0.0
    """How far the pelvis is lowered below its walking height at the end of the phase."""
    path: Callable[[np.ndarray], np.ndarray] | None = None
    """Instead of a target: the moving foot's rows (x, y, z, yaw, pitch) at these times since
    the phase began, for a motion timed to the second rather than to the phase (a kick)."""


@dataclass(frozen=True)
class Plan:
    """A motion sampled at the control period, ready to be played tick by tick."""

    dt_s: float
    com_xy_m: np.ndarray
    """(N, 2) centre of mass over the floor."""
    feet: np.ndarray
    """(2, N, 5) x, y, z, yaw, pitch of each foot (left first)."""
    zmp_xy_m: np.ndarray
    """(N, 2) reference ZMP the CoM path was solved for."""
    phase_index: np.ndarray
    """(N,) which phase each sample belongs to."""
    support: np.ndarray
    """(N,) the foot carrying the body: LEFT, RIGHT or BOTH."""
    pelvis_drop_m: np.ndarray
    """(N,) lowering of the pelvis below its walking height."""

    @property
    def samples(self) -> int:
        """Number of control ticks the plan lasts."""
        return len(self.phase_index)

    def pelvis_yaw_rad(self, k: int) -> float:
        """Heading of the pelvis: halfway between the two feet, so neither hip twists far."""
        yaw_left, yaw_right = self.feet[LEFT, k, 3], self.feet[RIGHT, k, 3]
        return float(yaw_right + 0.5 * math.remainder(yaw_left - yaw_right, math.tau))


def smooth_step(s: np.ndarray) -> np.ndarray:
    """Minimum-jerk interpolation 0 → 1, with zero speed and acceleration at both ends."""
    s = np.clip(s, 0.0, 1.0)
    return s * s * s * (10.0 - 15.0 * s + 6.0 * s * s)


def plan_motion(
    start: tuple[FootPose, FootPose],
    zmp_start_m: tuple[float, float],
    phases: list[Phase],
    dt_s: float,
    com_height_m: float,
) -> Plan:
    """Sample feet and ZMP phase by phase, then solve the CoM path from the ZMP."""
    counts = [max(1, round(p.duration_s / dt_s)) for p in phases]
    total = sum(counts)
    feet = np.empty((2, total, 5))
    zmp = np.empty((total, 2))
    phase_index = np.empty(total, dtype=int)
    support = np.empty(total, dtype=int)
    drop = np.empty(total)
    poses = [f.array() for f in start]
    zmp_now = np.asarray(zmp_start_m, dtype=float)
    drop_now = 0.0
    k = 0
    for i, (phase, n) in enumerate(zip(phases, counts, strict=True)):
        s = (np.arange(1, n + 1) / n)[:, None]
        span = slice(k, k + n)
        for foot in (LEFT, RIGHT):
            feet[foot, span] = poses[foot]
        if phase.foot is not None and phase.path is not None:
            rows = phase.path(dt_s * np.arange(1, n + 1))
            feet[phase.foot, span] = rows
            poses[phase.foot] = rows[-1].copy()
        elif phase.foot is not None and phase.target is not None:
            goal = phase.target.array()
            goal[3] = poses[phase.foot][3] + math.remainder(
                goal[3] - poses[phase.foot][3], math.tau
            )
            path = poses[phase.foot] + smooth_step(s) * (goal - poses[phase.foot])
            path[:, 2] += phase.lift_m * np.sin(np.pi * s[:, 0]) ** 2
            feet[phase.foot, span] = path
            poses[phase.foot] = goal
        zmp_goal = np.asarray(phase.zmp_end_m, dtype=float)
        zmp[span] = zmp_now + s * (zmp_goal - zmp_now)
        zmp_now = zmp_goal
        drop[span] = drop_now + smooth_step(s[:, 0]) * (phase.pelvis_drop_m - drop_now)
        drop_now = phase.pelvis_drop_m
        support[span] = BOTH if phase.foot is None else RIGHT - phase.foot
        phase_index[span] = i
        k += n
    com = lipm_com_path(zmp, dt_s, com_height_m)
    return Plan(
        dt_s=dt_s,
        com_xy_m=com,
        feet=feet,
        zmp_xy_m=zmp,
        phase_index=phase_index,
        support=support,
        pelvis_drop_m=drop,
    )


def lipm_com_path(zmp_xy_m: np.ndarray, dt_s: float, com_height_m: float) -> np.ndarray:
    """CoM path whose pendulum ZMP tracks the reference, at rest at the first and last sample.

    Least squares over the whole motion (a batch form of ZMP preview control): the ZMP error is
    weighed against the CoM jerk, and the ends are pinned to the reference with zero speed.
    """
    solver = _lipm_solver(len(zmp_xy_m), dt_s, com_height_m)
    return solver @ zmp_xy_m


@lru_cache(maxsize=64)
def _lipm_solver(samples: int, dt_s: float, com_height_m: float) -> np.ndarray:
    """The linear map from a ZMP reference to the CoM path (depends only on length and body)."""
    n = samples + 2 * _REST_PAD
    omega_sq = GRAVITY_M_S2 / com_height_m
    eye = np.eye(n)
    accel = (np.roll(eye, -1, axis=1) - 2 * eye + np.roll(eye, 1, axis=1))[1:-1] / dt_s**2
    zmp_rows = eye[1:-1] - accel / omega_sq
    jerk = (np.diff(eye, n=3, axis=0) / dt_s**3) * _JERK_WEIGHT
    pin = np.zeros((2 * _REST_PAD, n))
    pin[np.arange(_REST_PAD), np.arange(_REST_PAD)] = _PIN_WEIGHT
    pin[_REST_PAD + np.arange(_REST_PAD), n - _REST_PAD + np.arange(_REST_PAD)] = _PIN_WEIGHT
    system = np.vstack([zmp_rows, jerk, pin])
    # Right-hand side: the padded reference for the ZMP rows, zeros for jerk, the ends for pins.
    padded = np.zeros((n, samples))
    padded[_REST_PAD : _REST_PAD + samples] = np.eye(samples)
    padded[:_REST_PAD, 0] = 1.0
    padded[_REST_PAD + samples :, -1] = 1.0
    ends = np.vstack([padded[:_REST_PAD], padded[-_REST_PAD:]])
    rhs = np.vstack([padded[1:-1], np.zeros((len(jerk), samples)), _PIN_WEIGHT * ends])
    # Normal equations: the system is well conditioned (pins and jerk rows regularise it) and
    # this is ~100× faster than lstsq, which matters for plans of a new length (idle, kick).
    solution = np.linalg.solve(system.T @ system, system.T @ rhs)
    return solution[_REST_PAD : _REST_PAD + samples]


_REST_PAD = 3
"""Samples pinned at each end (three equal samples: position held, speed and acceleration 0)."""
_JERK_WEIGHT = 2e-6
_PIN_WEIGHT = 1e3
