"""Stage 4's guard against movers: the action the coordinator chose, checked against the paths
the movers' tracks (:mod:`services.perception.tracks`) predict, and where it would meet one the
nearest action that keeps clear.

Why: most coordination collisions were with the crossing shuttle, and three in four came with
it in view for under 0.6 s (``collisions_unseen``): on a collision course a mover crossing at
0.15 m/s stays 40° or more off the heading of a robot driving at 0.18 m/s, out of the flow
windows and often out of the image, so nothing that looks only at the current frame can see it
coming. But it had mostly been seen before, and the robot's own motion (from
:meth:`Floor.apparent_motion` of stage 1's flows) carries its tracks on the floor.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from schemas.cues import VisionCues
from services.models.motion_basis import MotionBasis
from services.perception.geometry import IDENTITY, Floor, Rigid
from services.perception.tracks import TrackConfig, Tracks

#: Actions turning at least this fast show where the robot turns about.
TURNING_RAD_S = 0.2


@dataclass(frozen=True)
class GuardConfig(TrackConfig):
    """How tracks are kept and how much room a mover is given."""

    horizon_s: float = 3.0
    """How far ahead paths are compared (a crossing at 0.15 m/s covers 0.45 m) …"""
    step_s: float = 0.1
    clearance_m: float = 0.32
    """… and the least distance kept between the robot's turning point and a mover's base:
    contact came at 0.27 m centre to centre, the base seen is the near face, 0.1 m nearer."""
    static_clearance_m: float = 0.22
    """The least distance an action the guard picks keeps from an obstacle standing still."""
    turn_weight: float = 0.2
    """Nearness of actions: (Δ speed)² + (weight · Δ turn rate)², m/s and rad/s."""


def anchor_path(
    motion: Rigid, frame_s: float, anchor: np.ndarray, config: GuardConfig
) -> np.ndarray:
    """Where the robot's ``anchor`` (a point fixed to it, floor frame) is at each step of the
    horizon (steps × 2), the robot repeating ``motion`` (its motion per frame of ``frame_s``)
    all the while. Fixed with the basis: :class:`MoverGuard` works them out once."""
    step = motion.scaled(config.step_s / frame_s)
    pose, path = IDENTITY, []
    for _ in range(round(config.horizon_s / config.step_s)):
        pose = step.then(pose)
        path.append(pose.apply(anchor))
    return np.array(path)


def clearance(
    path: np.ndarray, movers: Sequence[tuple[np.ndarray, np.ndarray]], config: GuardConfig
) -> float:
    """The least distance between the robot's anchor along ``path`` (:func:`anchor_path`) and
    any mover, each going on at its velocity."""
    if not movers:
        return math.inf
    times = config.step_s * np.arange(1, len(path) + 1)[:, None]
    return min(
        float(np.linalg.norm(position + velocity * times - path, axis=1).min())
        for position, velocity in movers
    )


def action_rates(motions: Sequence[Rigid], frame_s: float, config: GuardConfig) -> np.ndarray:
    """Per action, (speed, ``turn_weight`` · turn rate): how near two actions are."""
    return np.array([[m.shift_m[0], config.turn_weight * m.angle_rad] for m in motions]) / frame_s


def guarded(
    intended: int,
    paths: Sequence[np.ndarray],
    rates: np.ndarray,
    movers: Sequence[tuple[np.ndarray, np.ndarray]],
    config: GuardConfig,
    statics: Sequence[tuple[np.ndarray, np.ndarray]] = (),
) -> int:
    """``intended`` where it keeps ``clearance_m`` from every mover; else the action nearest
    it (``rates``: :func:`action_rates`) that does and keeps ``static_clearance_m`` from the
    obstacles that stand still (the coordinator keeps its own action clear of those: an
    action the guard picks must not drive into the box the coordinator was turning away
    from); else the one that keeps the most room from the movers. ``paths`` are the actions'
    :func:`anchor_path`."""
    if not movers:
        return intended
    gaps = [clearance(path, movers, config) for path in paths]
    if gaps[intended] >= config.clearance_m:
        return intended
    safe = [
        i
        for i, gap in enumerate(gaps)
        if gap >= config.clearance_m
        and clearance(paths[i], statics, config) >= config.static_clearance_m
    ]
    if not safe:
        return int(np.argmax(gaps))
    return min(safe, key=lambda i: float(((rates[i] - rates[intended]) ** 2).sum()))


@dataclass
class MoverGuard:
    """:class:`Tracks` and :func:`guarded` for one robot: each action's motion per frame, from
    stage 1's expected flows, and the robot's turning point (the middle of its axle), which
    it keeps clear of movers."""

    tracks: Tracks
    motions: list[Rigid]
    """Per action, the robot's motion in one frame (its new floor frame in its old one)."""
    anchor: np.ndarray
    frame_s: float
    config: GuardConfig
    paths: list[np.ndarray] = field(init=False)
    """Per action, :func:`anchor_path`."""
    rates: np.ndarray = field(init=False)
    """:func:`action_rates`."""

    def __post_init__(self) -> None:
        self.paths = [anchor_path(m, self.frame_s, self.anchor, self.config) for m in self.motions]
        self.rates = action_rates(self.motions, self.frame_s, self.config)

    @classmethod
    def from_basis(
        cls,
        floor: Floor,
        basis: MotionBasis,
        actions: list[str],
        frame_s: float,
        config: GuardConfig | None = None,
    ) -> MoverGuard | None:
        """None where an action's flow does not place it on the floor."""
        centers = np.asarray(basis.centers_px)
        apparent = [floor.apparent_motion(centers, basis.expected_flow_px(a)) for a in actions]
        if any(m is None for m in apparent):
            return None
        motions = [m.inverse() for m in apparent if m is not None]
        # Every turn (spin, pivot, curve) turns about a point on the wheels' axle: the median
        # of their centres is the axle's middle (a quick spin's flow overruns the block
        # matcher's search and puts its centre some centimetres off).
        centres = [m.fixed_point() for m in motions if abs(m.angle_rad) >= TURNING_RAD_S * frame_s]
        if len(centres) < 3:
            return None
        anchor = np.median(np.array(centres), axis=0)
        config = config or GuardConfig()
        return cls(Tracks(floor, config), motions, anchor, frame_s, config)

    def reset(self) -> None:
        """A new episode: nothing seen yet."""
        self.tracks = Tracks(self.tracks.floor, self.config)

    def motion(self, last: int, frames: float) -> Rigid:
        """How the robot moved while ``last`` ran for ``frames`` frames (its new floor frame in
        its old one). A seam, like :meth:`movers`: ``benchmarks/sketch_oracle.py`` puts the
        sim's truth here to bound what the guard could do."""
        return self.motions[last].scaled(frames)

    def movers(self, t_s: float) -> list[tuple[np.ndarray, np.ndarray]]:
        """The movers kept clear of at ``t_s``: the tracks' (:meth:`Tracks.movers`)."""
        return self.tracks.movers(t_s)

    def decide(self, intended: int, last: int, frames: float, cues: VisionCues | None) -> int:
        """The action to run instead of ``intended`` (itself where it is safe), after ``last``
        ran for ``frames`` frames and ``cues`` came of its end."""
        self.tracks.moved(self.motion(last, frames))
        if cues is None:
            return intended
        self.tracks.saw(cues.blobs, cues.stamp_s)
        movers = self.movers(cues.stamp_s)
        statics = self.tracks.statics(cues.stamp_s)
        return guarded(intended, self.paths, self.rates, movers, self.config, statics)
