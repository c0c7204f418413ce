"""Obstacles followed on the floor in and out of view, so that a mover that has left the image
is still predicted: sightings (where an obstacle blob's lowest row meets the floor) in a frame
fixed to the floor, and a velocity fitted per track."""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from schemas.cues import Blob
from services.perception.geometry import IDENTITY, Floor, Rigid

#: Ages compared with ``fit_s`` and ``keep_s`` get this much slack. Why: they are multiples of
#: the frame period, so a sighting is often exactly that old, and whether it counted was left
#: to the rounding of sim stamps, which depends on how long the sim had run: a part of the
#: evaluation gave other figures after another part than alone.
STAMP_SLACK_S = 1e-6


@dataclass(frozen=True)
class TrackConfig:
    """How obstacle tracks are kept and when one is a mover."""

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

    def add(self, t_s: float, xy: np.ndarray, config: TrackConfig) -> None:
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

    def moving(self, config: TrackConfig) -> bool:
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
    config: TrackConfig = field(default_factory=TrackConfig)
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
