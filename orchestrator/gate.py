"""The experimenter's gate on one robot: every decision of the experiment is taken at the end of
a primitive, with the world standing still.

The sim queues each command of a gated robot (status ``queued``) until the experimenter
releases it (fixture ``release_robot``). While a command waits the robot waits, so the sim
does not advance: when the experimenter sees the queued status it has every frame, status,
contact and ground-truth pose up to the end of the primitive before, and the brain that sent
the command has already acted on that primitive's cues. Whether an episode ends, a trial is
judged or the next command runs is thus decided on one fixed state, however long the bus and
the machine take: over zenoh and in process, a seed gives the same run (contract 12).
"""

from __future__ import annotations

import time
from collections.abc import Callable

from schemas import keys
from schemas.commands import FixtureAck, PrimitiveStatus, SimFixture
from services.runtime import Node, Publisher

RESEND_S = 10.0
"""Wall seconds after which an unanswered fixture or first request of a step is sent again:
right after the router came back, a service's token can be seen before its subscriptions,
and a message sent then is lost. Sending again is safe: until the experimenter releases the
first command of a step, nothing in the world has moved, and brains ignore a repeated request."""


class GateTimeout(TimeoutError):
    """The graph did not reach the next decision within the wall-clock limit (a stuck service)."""


class Gate:
    """Holds one robot's commands for the experimenter's say-so."""

    def __init__(self, node: Node, fixtures: Publisher[SimFixture], world: str, robot: str):
        self.fixtures, self.robot = fixtures, robot
        self.acks: dict[int, FixtureAck] = {}
        """Acks of the fixtures :meth:`apply` waits for (a release's ack is not kept)."""
        self._awaited: set[int] = set()
        self.held: PrimitiveStatus | None = None
        """The command waiting for a release, if any."""
        node.subscribe(keys.primitive_status(world, robot), PrimitiveStatus, self._on_status)
        node.subscribe(keys.fixture_ack(world), FixtureAck, self._on_ack)

    def _on_ack(self, ack: FixtureAck) -> None:
        if ack.fixture_seq in self._awaited:
            self.acks[ack.fixture_seq] = ack

    def apply(
        self, fixture: SimFixture, pump: Callable[[], object], wall_timeout_s: float = 120.0
    ) -> FixtureAck:
        """Put a fixture and pump until the sim acknowledges it (sent again while it does not)."""
        end = resend = time.monotonic()
        end += wall_timeout_s
        self._awaited.add(fixture.seq)
        while fixture.seq not in self.acks:
            now = time.monotonic()
            if now > end:
                raise GateTimeout(f"the sim did not acknowledge the {fixture.action} fixture")
            if now >= resend:
                self.fixtures.put(fixture)
                resend = now + RESEND_S
            pump()
        self._awaited.discard(fixture.seq)
        return self.acks.pop(fixture.seq)

    def _on_status(self, status: PrimitiveStatus) -> None:
        if status.state == "queued":
            self.held = status
        elif self.held is not None and status.command_seq == self.held.command_seq:
            self.held = None  # cancelled (the robot was placed) or started

    def release(self) -> None:
        """Let the held command run."""
        self.held = None
        self.fixtures.put(
            SimFixture(seq=self.fixtures.next_seq(), action="release_robot", target=self.robot)
        )

    def run(
        self,
        pump: Callable[[], object],
        over: Callable[[], bool],
        resting: Callable[[], bool],
        wall_timeout_s: float,
        what: str,
        resend: Callable[[], object] | None = None,
    ) -> None:
        """Pump until ``over()`` holds at a decision point, releasing every command before.

        A decision point is a held command, or a brain ``resting`` (it said it is done and
        sends no command). ``over`` is asked only there, so it sees one fixed state.
        ``resend`` puts the step's request again while no command of it has come.
        """
        end = time.monotonic() + wall_timeout_s
        again = time.monotonic() + RESEND_S
        started = False
        while True:
            if self.held is not None or resting():
                started = True
                if over():
                    return
                if self.held is not None:
                    self.release()
            now = time.monotonic()
            if now > end:
                raise GateTimeout(f"timed out waiting for {what}")
            if resend is not None and not started and now > again:
                resend()
                again = now + RESEND_S
            pump()
