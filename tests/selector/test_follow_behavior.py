"""The selector following a behavior (``--follow-behavior``), on the in-memory bus: a request
that comes while a primitive runs takes effect at that primitive's end, and the next primitive
is chosen only once the behavior has weighed the last frame and its requests up to then have
come, in whatever order the three arrive."""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from schemas import keys
from schemas.base import Message
from schemas.codec import decode, encode
from schemas.commands import PrimitiveCommand, PrimitiveStatus
from schemas.learning import BehaviorSeen, ModuleRequest
from services.runtime import MemoryBroker, MemoryBus, Node
from services.selector.follow import FollowBehavior
from services.selector.service import SelectorService, SelectorSettings
from tests.learner.approach_fakes import description, frame

ROBOT = "hoap1"


class Rig:
    """A selector service and a stand-in for the sim, the vision and the behavior."""

    def __init__(self, tmp_path: Path, follow: bool) -> None:
        broker = MemoryBroker()
        self.node = Node(MemoryBus(broker), "selector", ROBOT, "w")
        settings = SelectorSettings(
            world="w", robot=ROBOT, store_dir=tmp_path, follow_behavior=follow
        )
        SelectorService(self.node, settings, description())
        self.others = MemoryBus(broker)
        self.commands: list[PrimitiveCommand] = []
        self.others.subscribe(
            keys.cmd("w", ROBOT),
            lambda _k, payload: self.commands.append(decode(payload, PrimitiveCommand)),
        )

    def put(self, key: str, message: Message) -> None:
        self.others.put(key, encode(message))
        self.node.drain()

    def ask(self, module: str, trial: int) -> None:
        self.put(
            keys.module_request("w", ROBOT), ModuleRequest(robot=ROBOT, module=module, trial=trial)
        )

    def end(self, command: PrimitiveCommand) -> None:
        """The sim ends the command; the vision sends its last frame (no ball in it)."""
        status = PrimitiveStatus(
            robot=ROBOT, command_seq=command.seq, primitive=command.primitive, state="done"
        )
        self.put(keys.primitive_status("w", ROBOT), status)
        self.put(keys.cues("w", ROBOT), frame(command.seq, []))

    def seen(self, command: PrimitiveCommand, trial: int) -> None:
        seen = BehaviorSeen(robot=ROBOT, command_seq=command.seq, trial=trial)
        self.put(keys.behavior_seen("w", ROBOT), seen)


@contextmanager
def searching(tmp_path: Path, follow: bool) -> Iterator[tuple[Rig, PrimitiveCommand]]:
    """A rig whose selector runs a search, and the search's first look."""
    rig = Rig(tmp_path, follow)
    try:
        rig.ask("search", 1)
        [look] = rig.commands
        yield rig, look
    finally:
        rig.node.close()
        rig.others.close()


def test_a_request_during_a_primitive_waits_for_its_end_and_the_behaviors_word(
    tmp_path: Path,
) -> None:
    with searching(tmp_path, follow=True) as (rig, look):
        rig.ask("back_off", 2)
        assert rig.commands == [look], "a running look is not cut short"
        rig.end(look)
        assert rig.commands == [look], "the behavior has not weighed the look's last frame yet"
        rig.seen(look, 2)
        [_, started] = rig.commands
        assert (started.seq, started.primitive) == (2, "idle"), "the back-off's look, at the end"


def test_the_behaviors_word_before_its_request_waits_for_the_request(tmp_path: Path) -> None:
    with searching(tmp_path, follow=True) as (rig, look):
        rig.end(look)
        rig.seen(look, 2)  # it asked for trial 2 on that frame; the request is on its way
        assert rig.commands == [look]
        rig.ask("back_off", 2)
        assert [c.primitive for c in rig.commands] == ["idle", "idle"], "the back-off's look"


def test_without_a_behavior_the_next_primitive_follows_the_frame_at_once(tmp_path: Path) -> None:
    with searching(tmp_path, follow=False) as (rig, look):
        rig.end(look)
        assert rig.commands[-1].primitive == "back_step_left", "the search goes on at once"


def test_the_word_may_come_before_the_frame_and_old_words_are_dropped() -> None:
    follow = FollowBehavior()
    follow.weighed(BehaviorSeen(robot=ROBOT, command_seq=3, trial=0))
    follow.weighed(BehaviorSeen(robot=ROBOT, command_seq=4, trial=0))
    last = frame(4, [])
    follow.frame = last
    released = follow.release()
    assert released is not None and released[0] == [] and released[1] is last
    assert follow.seen == {} and follow.release() is None
