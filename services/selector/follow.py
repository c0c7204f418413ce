"""The selector following a behavior in lockstep (contract 4): a command's last frame is held
until the behavior has weighed it and its requests up to then have come; a request made while
a command runs is held until then. So a request takes effect at the end of the primitive it
came in, whatever the order the frame, the behavior's word and the request arrive in."""

from __future__ import annotations

from schemas.cues import VisionCues
from schemas.learning import BehaviorSeen, ModuleRequest


class FollowBehavior:
    """What waits for the behavior's word on a command's last frame."""

    def __init__(self) -> None:
        self.frame: VisionCues | None = None
        """The last frame of the running command, until the behavior has weighed it."""
        self.requests: list[ModuleRequest] = []
        self.seen: dict[int, int] = {}
        """Command → the behavior's newest request's trial when it had weighed its last frame."""
        self.trial = 0
        """The newest request's trial."""

    def hold(self, request: ModuleRequest, running: bool) -> bool:
        """Whether ``request`` waits (a command runs); else it starts now."""
        self.trial = max(self.trial, request.trial)
        if running:
            self.requests.append(request)
        return running

    def weighed(self, seen: BehaviorSeen) -> None:
        self.seen[seen.command_seq] = seen.trial

    def release(self) -> tuple[list[ModuleRequest], VisionCues] | None:
        """The held requests and frame, once the behavior has weighed the frame and its
        requests up to then have come; else None."""
        frame = self.frame
        if frame is None or self.seen.get(frame.command_seq, self.trial + 1) > self.trial:
            return None
        self.seen = {seq: t for seq, t in self.seen.items() if seq > frame.command_seq}
        self.frame = None
        requests, self.requests = self.requests, []
        return requests, frame
