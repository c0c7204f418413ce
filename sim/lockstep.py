"""The lockstep scheduler (contract 4), pure: who runs, who waits, who timed out.

A robot is *waiting* from the moment its primitive ends until its brain sends the next
command; the sim advances only while no robot waits. While every brain of the robot that has
announced itself is alive (:class:`Attendance`, from liveliness tokens), the sim waits for it
as long as it takes: a slow or loaded machine makes a run slower, never different. Only a
robot whose brain is gone (or that never had one) is silent after ``silent_timeout_s`` of
wall-clock time (``startup_timeout_s`` before its first command) and gets a safe stop held for
``hold_s`` of sim time, and then waits again. A primitive that runs past ``max_primitive_s``
of sim time is stopped. The wall clock is injected.
"""

from __future__ import annotations

import math
import threading
from collections import defaultdict
from collections.abc import Callable
from dataclasses import dataclass
from enum import Enum


class Phase(Enum):
    """What a robot is doing in the lockstep."""

    WAITING = "waiting"
    RUNNING = "running"
    HOLDING = "holding"


@dataclass
class Slot:
    """One robot's place in the lockstep."""

    phase: Phase = Phase.WAITING
    command_seq: int = 0
    primitive: str = ""
    started_sim_s: float = 0.0
    waiting_since_wall_s: float = 0.0
    hold_until_sim_s: float = 0.0
    commanded: bool = False
    gated: bool = False
    """Each command waits (queued) until the experimenter releases it."""
    released: bool = False
    """The experimenter released the robot before its next command arrived."""


class Attendance:
    """Which robots have every brain that announced itself alive (thread-safe: liveliness
    changes arrive in the transport's thread, the lockstep reads them in the sim's)."""

    def __init__(self, wall_clock_s: Callable[[], float]) -> None:
        self.wall_clock_s = wall_clock_s
        self._lock = threading.Lock()
        self._live: defaultdict[str, set[str]] = defaultdict(set)
        self._gone: defaultdict[str, set[str]] = defaultdict(set)
        self._since: dict[str, float] = {}

    def update(self, robot: str, service: str, alive: bool) -> None:
        """A brain of ``robot`` appeared (``alive``) or went away."""
        with self._lock:
            if alive:
                self._live[robot].add(service)
                self._gone[robot].discard(service)
            elif service in self._live[robot]:
                self._live[robot].discard(service)
                self._gone[robot].add(service)
                self._since[robot] = self.wall_clock_s()

    def unattended_since(self, robot: str) -> float | None:
        """None while the robot's brains are all alive; else the wall time one went (-inf when
        it never had one)."""
        with self._lock:
            if self._live[robot] and not self._gone[robot]:
                return None
            return self._since.get(robot, -math.inf) if self._gone[robot] else -math.inf


class Lockstep:
    """Tracks every registered robot's phase and decides when the sim may advance."""

    def __init__(
        self,
        wall_clock_s: Callable[[], float],
        silent_timeout_s: float = 10.0,
        startup_timeout_s: float = 60.0,
        max_primitive_s: float = 20.0,
        hold_s: float = 0.5,
        attendance: Attendance | None = None,
    ) -> None:
        self.wall_clock_s = wall_clock_s
        self.attendance = attendance or Attendance(wall_clock_s)
        self.silent_timeout_s = silent_timeout_s
        self.startup_timeout_s = startup_timeout_s
        self.max_primitive_s = max_primitive_s
        self.hold_s = hold_s
        self.slots: dict[str, Slot] = {}

    def register(self, robot: str) -> None:
        """Add a robot, waiting for its first command."""
        self.slots[robot] = Slot(waiting_since_wall_s=self.wall_clock_s())

    def busy_reason(self, robot: str) -> str | None:
        """Why a new command for ``robot`` cannot start now, or None when it can."""
        slot = self.slots.get(robot)
        if slot is None:
            return f"no robot {robot!r} in this world"
        if slot.phase is Phase.RUNNING:
            return f"busy: {slot.primitive} (command {slot.command_seq}) is still running"
        return None

    def start(self, robot: str, command_seq: int, primitive: str, now_sim_s: float) -> None:
        """A command was accepted: the robot runs it (ending any hold)."""
        slot = self.slots[robot]
        slot.phase = Phase.RUNNING
        slot.command_seq = command_seq
        slot.primitive = primitive
        slot.started_sim_s = now_sim_s
        slot.commanded = True

    def finish(self, robot: str) -> None:
        """The robot's primitive (or hold) ended: it waits for its brain."""
        slot = self.slots[robot]
        slot.phase = Phase.WAITING
        slot.waiting_since_wall_s = self.wall_clock_s()

    def hold(self, robot: str, now_sim_s: float) -> None:
        """The brain is silent: hold a safe stop for ``hold_s`` of sim time."""
        slot = self.slots[robot]
        slot.phase = Phase.HOLDING
        slot.primitive = "stop"
        slot.started_sim_s = now_sim_s
        slot.hold_until_sim_s = now_sim_s + self.hold_s

    def silent(self) -> list[str]:
        """Waiting robots with no live brain, silent past their timeout."""
        now = self.wall_clock_s()
        late = []
        for robot, slot in self.slots.items():
            if slot.phase is not Phase.WAITING:
                continue
            gone = self.attendance.unattended_since(robot)
            if gone is None:
                continue
            limit = self.silent_timeout_s if slot.commanded else self.startup_timeout_s
            if now - max(slot.waiting_since_wall_s, gone) >= limit:
                late.append(robot)
        return late

    def overran(self, robot: str, now_sim_s: float) -> bool:
        """True when the robot's primitive has run past ``max_primitive_s``."""
        slot = self.slots[robot]
        return slot.phase is Phase.RUNNING and now_sim_s - slot.started_sim_s > (
            self.max_primitive_s
        )

    def hold_over(self, robot: str, now_sim_s: float) -> bool:
        """True when the robot's safe hold has lasted its time."""
        slot = self.slots[robot]
        return slot.phase is Phase.HOLDING and now_sim_s >= slot.hold_until_sim_s - 1e-9

    def can_advance(self) -> bool:
        """True when there are robots and none of them waits."""
        return bool(self.slots) and all(s.phase is not Phase.WAITING for s in self.slots.values())

    def robots_in(self, phase: Phase) -> list[str]:
        """Robots in a phase, sorted."""
        return sorted(r for r, s in self.slots.items() if s.phase is phase)
