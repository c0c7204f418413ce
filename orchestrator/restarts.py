"""The experimenter's watch on the graph's services: a step cut by a restart is run again.

Every service declares a liveliness token; when one goes (killed, crashed, or cut off with the
router) and comes back, the step the experimenter was in (an episode, a trial, stage 1) may
have lost messages and a restarted brain has lost what it had not saved. The experimenter
then waits until every service it has seen is back and runs the step again from its start:
brains save what they learned at the end of every episode and a repeated episode starts from
the state before its first try, so a run with restarts gives what an uninterrupted run gives.
"""

from __future__ import annotations

import logging
import threading
import time
from collections.abc import Callable
from typing import TypeVar

from schemas import keys
from services.runtime import Node

log = logging.getLogger("visuomotor.experimenter")
T = TypeVar("T")
MAX_TRIES = 20
"""Tries of one step before the run gives up (a service that keeps dying)."""


class Interrupted(RuntimeError):
    """A service went away during a step."""


class Restarts:
    """Counts services going away (thread-safe: liveliness arrives in the transport's thread)."""

    def __init__(self, node: Node, world: str, pump: Callable[[], object]) -> None:
        """``pump`` lets the graph work a little (a spin of the node, a round in process)."""
        self._pump = pump
        self._own = keys.alive(world, node.service, node.robot)
        self._lock = threading.Lock()
        self._alive: set[str] = set()
        self._seen: set[str] = set()
        self.gone = 0
        """How many times a service's token went away."""
        self.replays = 0
        """Steps run again."""
        self.mark = 0
        """``gone`` when the current step began."""
        node.bus.watch_alive(keys.alive(world, "*", "*"), self._on_alive)

    def _on_alive(self, key: str, alive: bool) -> None:
        if key == self._own:
            return
        with self._lock:
            if alive:
                self._alive.add(key)
                self._seen.add(key)
            elif key in self._alive:
                self._alive.discard(key)
                self.gone += 1
                log.warning("%s went away", key)

    def summary(self) -> dict[str, int]:
        """What a run's report counts: services that went away, steps run again."""
        return {"services_gone": self.gone, "steps_run_again": self.replays}

    def missing(self) -> set[str]:
        """Services seen before that are not alive now."""
        with self._lock:
            return self._seen - self._alive

    def run(
        self,
        what: str,
        step: Callable[[], T],
        wall_timeout_s: float = 300.0,
    ) -> T:
        """``step()`` once every service seen is alive, run again from its start while a
        service goes away during it."""
        for _ in range(MAX_TRIES):
            end = time.monotonic() + wall_timeout_s
            while self.missing():
                if time.monotonic() > end:
                    raise TimeoutError(f"{sorted(self.missing())} did not come back")
                self.settle(0.1)
            self.mark = self.gone
            try:
                return step()
            except Interrupted:
                self.replays += 1
                log.warning("%s cut by a restart: running it again", what)
        raise RuntimeError(f"{what} was cut {MAX_TRIES} times")

    def pump(self) -> None:
        """Let the graph work a little; Interrupted when a service went away during the step."""
        if self.gone != self.mark:
            raise Interrupted("a service went away")
        self._pump()

    def settle(self, seconds: float) -> None:
        """Let the graph work for about ``seconds`` (while services come back)."""
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            self._pump()
