"""One primitive at a time, in lockstep: pair a finished command's status with its last cues.

A brain decides on the cues of the finished primitive's last frame (contract 4);
status and cues come on different keys from different services, in either order, so the
driver waits for both (a refused or stopped command ends without cues).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

from schemas.commands import PrimitiveCommand, PrimitiveStatus
from schemas.cues import VisionCues


@dataclass(frozen=True)
class Finished:
    """A command that ended: its primitive, how it ended, and the cues of its last frame."""

    primitive: str
    status: PrimitiveStatus
    cues: VisionCues | None


class ActionDriver:
    """Tracks the one outstanding command of a robot."""

    def __init__(self, robot: str) -> None:
        self.robot = robot
        self._seq = 0
        self.last: PrimitiveCommand | None = None
        self.pending: PrimitiveCommand | None = None
        self._status: PrimitiveStatus | None = None
        self._cues: VisionCues | None = None

    def command(self, primitive: str, params: dict[str, float] | None = None) -> PrimitiveCommand:
        """The next command to publish; it becomes the outstanding one."""
        self._seq += 1
        self.pending = self.last = PrimitiveCommand(
            seq=self._seq, robot=self.robot, primitive=primitive, params=params or {}
        )
        self._status = self._cues = None
        return self.pending

    def resumer(
        self, active: Callable[[], bool], send: Callable[[PrimitiveCommand], object]
    ) -> Callable[[], None]:
        """What a brain does after a handler failed (``Node.after_error``): while its task is
        ``active`` and no command is outstanding, it sends its last command again, so one bad
        message never leaves the robot waiting for a command that will not come."""

        def resume() -> None:
            if active() and self.pending is None and self.last is not None:
                send(self.command(self.last.primitive, dict(self.last.params)))

        return resume

    def cancel(self) -> None:
        """Stop waiting (the task changed)."""
        self.pending = self._status = self._cues = None

    def on_status(self, status: PrimitiveStatus) -> Finished | None:
        if self.pending is None or status.command_seq != self.pending.seq:
            return None
        if status.state in ("running", "queued"):
            return None
        self._status = status
        return self._ready()

    def on_cues(self, cues: VisionCues) -> Finished | None:
        if self.pending is None or cues.command_seq != self.pending.seq:
            return None
        if cues.last_of_command:
            self._cues = cues
        return self._ready()

    def _ready(self) -> Finished | None:
        status, pending = self._status, self.pending
        if status is None or pending is None:
            return None
        ended_without_frames = status.state == "refused"
        if self._cues is None and not ended_without_frames:
            return None
        finished = Finished(pending.primitive, status, self._cues)
        self.pending = self._status = self._cues = None
        return finished
