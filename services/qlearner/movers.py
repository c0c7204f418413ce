"""Stage 4's guard against movers: obstacles followed on the floor, in and out of view.

Why: most coordination collisions were with the crossing shuttle, and three in four came with
it in view for under 0.6 s (``collisions_unseen``): on a collision course a mover crossing at
0.15 m/s stays 40° or more off the heading of a robot driving at 0.18 m/s, out of the flow
windows and often out of the image, so nothing that looks only at the current frame can see it
coming. But it had mostly been seen before. :class:`Tracks` keeps every obstacle sighting as
a point on the floor in a frame fixed to the floor (the robot's own motion from
:func:`ground.Floor.apparent_motion` of stage 1's flows carries the robot through it), fits
each track a velocity, and predicts a mover on after it has left the view. :func:`guarded`
then checks the action the coordinator chose against the movers' predicted paths and, where
it would meet one, takes the action nearest it that keeps clear.

Sightings are the vision's obstacle colour blobs, placed by where their lowest row meets the
floor: a box's base is on the floor, and a pixel there is a floor point.
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from schemas.cues import Blob, VisionCues
from services.models.motion_basis import MotionBasis
from services.qlearner.ground import IDENTITY, Floor, Rigid

#: Actions turning at least this fast show where the robot turns about.
TURNING_RAD_S = 0.2
#: Ages compared with ``fit_s`` and ``keep_s`` get this much slack. Why: they are multiples of
#: the frame period, so a sighting is often exactly that old, and whether it counted was left
#: to the rounding of sim stamps, which depends on how long the sim had run: a part of the
#: evaluation gave other figures after another part than alone.
STAMP_SLACK_S = 1e-6


@dataclass(frozen=True)
class GuardConfig:
    """How tracks are kept and how much room a mover is given."""

    gate_m: float = 0.35
    """A sighting this near a track's prediction continues it."""
    fit_s: float = 1.5
    """Sightings this recent give a track its velocity (a least-squares line) …"""
    fit_least: int = 3
    """… from at least this many of them."""
    mover_m_s: float = 0.07
    """A track is a mover when its velocity is at least this …"""
    significance: float = 3.0
    """… and by this many standard errors of its fitted speed: a static box's base, a pixel of
    which spans 9 cm at 1 m, wobbles by as much as the shuttle moves."""
    keep_s: float = 6.0
    """A track unseen this long is dropped (a mover turns back at the end of its way)."""
    missed_drop: int = 2
    """A track whose prediction lies in view, unseen this many decisions in a row, is dropped:
    it went elsewhere."""
    view_margin_px: float = 8.0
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


@dataclass(eq=False)
class Track:
    """Sightings (sim time, floor-fixed point) of one obstacle (equal only to itself)."""

    sightings: deque[tuple[float, np.ndarray]] = field(default_factory=lambda: deque(maxlen=32))
    velocity: np.ndarray = field(default_factory=lambda: np.zeros(2))
    speed_error: float = math.inf
    missed: int = 0

    @property
    def last_s(self) -> float:
        return self.sightings[-1][0]

    def at(self, t_s: float) -> np.ndarray:
        """Where it is predicted at ``t_s`` (floor-fixed frame)."""
        t, xy = self.sightings[-1]
        return xy + self.velocity * (t_s - t)

    def add(self, t_s: float, xy: np.ndarray, config: GuardConfig) -> None:
        self.sightings.append((t_s, xy))
        self.missed = 0
        recent = [(t, p) for t, p in self.sightings if t_s - t <= config.fit_s + STAMP_SLACK_S]
        if len(recent) >= config.fit_least and recent[-1][0] - recent[0][0] > 1e-6:
            times = np.array([t for t, _ in recent])
            points = np.array([p for _, p in recent])
            fit, residuals = np.polyfit(times - times.mean(), points, 1, full=True)[:2]
            self.velocity = fit[0]
            # The slope's standard error from the line's residuals (n − 2 degrees of freedom).
            spread = float(((times - times.mean()) ** 2).sum())
            scatter = float(np.sum(residuals)) / max(len(times) - 2, 1) if len(residuals) else 0.0
            self.speed_error = math.sqrt(scatter / 2.0 / spread)

    def moving(self, config: GuardConfig) -> bool:
        """Fast enough, and by more than ``significance`` standard errors of its speed."""
        speed = float(np.linalg.norm(self.velocity))
        return speed >= config.mover_m_s and speed >= config.significance * self.speed_error


def base_pixel(blob: Blob) -> tuple[float, float]:
    """Where the blob meets the floor: the middle of its lowest row."""
    _, y, _, h = blob.bbox_px
    return (blob.center_px[0], float(y + h - 1))


@dataclass
class Tracks:
    """Obstacle tracks in a floor-fixed frame; ``pose`` maps the robot's floor frame into it."""

    floor: Floor
    config: GuardConfig = field(default_factory=GuardConfig)
    pose: Rigid = IDENTITY
    tracks: list[Track] = field(default_factory=list)

    def moved(self, robot_motion: Rigid) -> None:
        """The robot moved by ``robot_motion`` (its new floor frame in its old one)."""
        self.pose = robot_motion.then(self.pose)

    def saw(self, blobs: Sequence[Blob], t_s: float) -> None:
        """One decision's obstacle blobs at sim time ``t_s``."""
        points = [self.floor.point(base_pixel(b)) for b in blobs if b.label == "obstacle"]
        fresh = [self.pose.apply(p) for p in points if p is not None]
        free = list(self.tracks)
        for xy in fresh:
            near = min(free, key=lambda tr: float(np.linalg.norm(tr.at(t_s) - xy)), default=None)
            if near is not None and np.linalg.norm(near.at(t_s) - xy) <= self.config.gate_m:
                near.add(t_s, xy, self.config)
                free.remove(near)
            else:
                track = Track()
                track.add(t_s, xy, self.config)
                self.tracks.append(track)
        back = self.pose.inverse()
        for track in free:
            if self.floor.in_view(back.apply(track.at(t_s)), self.config.view_margin_px):
                track.missed += 1
        self.tracks = [
            tr
            for tr in self.tracks
            if tr.missed < self.config.missed_drop
            and t_s - tr.last_s <= self.config.keep_s + STAMP_SLACK_S
        ]

    def movers(self, t_s: float) -> list[tuple[np.ndarray, np.ndarray]]:
        """Each mover's predicted (position, velocity) at ``t_s`` in the robot's floor frame."""
        back = self.pose.inverse()
        turn = back.rotation
        return [
            (back.apply(tr.at(t_s)), turn @ tr.velocity)
            for tr in self.tracks
            if tr.moving(self.config)
        ]

    def statics(self, t_s: float) -> list[tuple[np.ndarray, np.ndarray]]:
        """Where each obstacle that does not move is, in the robot's floor frame (velocity 0)."""
        back = self.pose.inverse()
        return [
            (back.apply(tr.at(t_s)), np.zeros(2))
            for tr in self.tracks
            if not tr.moving(self.config)
        ]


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
    paths: list[np.ndarray] = field(init=False)
    """Per action, :func:`anchor_path`."""
    rates: np.ndarray = field(init=False)
    """:func:`action_rates`."""

    def __post_init__(self) -> None:
        config = self.tracks.config
        self.paths = [anchor_path(m, self.frame_s, self.anchor, config) for m in self.motions]
        self.rates = action_rates(self.motions, self.frame_s, config)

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
        return cls(Tracks(floor, config or GuardConfig()), motions, anchor, frame_s)

    def reset(self) -> None:
        """A new episode: nothing seen yet."""
        self.tracks = Tracks(self.tracks.floor, self.tracks.config)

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
        config = self.tracks.config
        statics = self.tracks.statics(cues.stamp_s)
        return guarded(intended, self.paths, self.rates, movers, config, statics)
