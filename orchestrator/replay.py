"""Replay a recording into one fresh service and compare what it says with what was recorded.

The service (``--only``: a process of the compose file, e.g. ``vision-mobile``, whose command
line gives its settings, or ``SERVICE-ROBOT`` with the service's default settings) is built on
the in-memory bus with its robot's description from the recording (the recorder stores it,
see :mod:`orchestrator.record`). Its inputs are the keys it subscribes to: every recorded
message on them is fed in recorded order, and the service handles each before the next, as it
did in lockstep. A message on a key the service both reads and writes (a qlearner's own model
announcements) is not fed when the replayed service has already published it: it is the
service hearing itself.

Its outputs are the keys it published on during the replay; per key, the replayed messages are
compared with every recorded message on that key, decoded and with wall-clock-only fields
(:data:`WALL_CLOCK_FIELDS`) set aside; health counters are never compared. A key that other
services also published on in the recorded run (``cmd`` while the qlearner drives) shows
their messages as differences.

Model stores: the service works on a scratch copy of ``store_dir`` (empty without one), so
the run's folder is never written to. A service that reads announced models (vision, the
qlearner, the selector) needs the run's models folder; a learner starts from the empty store
the recorded learner started from.
"""

from __future__ import annotations

import shutil
import tempfile
from collections import Counter, defaultdict
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from mcap.reader import make_reader

from orchestrator import compose
from orchestrator.record import robot_of
from schemas import keys
from schemas.base import Message
from schemas.codec import decode, encode
from schemas.commands import RobotDescription
from schemas.cues import VisionCues
from schemas.health import ServiceHealth
from schemas.topics import topic_for_key
from services.learner.service import LearnerSettings
from services.learner.service import attach as attach_learner
from services.qlearner.service import QLearnerService, QLearnerSettings
from services.runtime import BrainSettings, MemoryBroker, MemoryBus, Node
from services.runtime.entry import settings_from_args
from services.selector.service import SelectorService, SelectorSettings
from services.vision.service import VisionSettings
from services.vision.service import attach as attach_vision

#: Fields that hold wall-clock measurements, which no two runs share.
WALL_CLOCK_FIELDS: dict[type[Message], frozenset[str]] = {
    VisionCues: frozenset({"latency_s"}),
}
#: Models never compared: counters of the process, not of the run.
UNCOMPARED: frozenset[type[Message]] = frozenset({ServiceHealth})

#: A brain service: its settings class and how it binds to a node.
Build = Callable[[Node, Any, RobotDescription], object]
BRAINS: dict[str, tuple[type[BrainSettings], Build]] = {
    "vision": (VisionSettings, attach_vision),
    "learner": (LearnerSettings, attach_learner),
    "qlearner": (QLearnerSettings, QLearnerService),
    "selector": (SelectorSettings, SelectorService),
}


class ReplayError(ValueError):
    """A replay that cannot start: the message says what is missing, on one line."""


@dataclass(frozen=True)
class Recorded:
    """One message of a recording, as sent."""

    key: str
    payload: bytes


@dataclass(frozen=True)
class Target:
    """The service to replay and the settings it runs with."""

    service: str
    settings: BrainSettings


def read(path: Path) -> list[Recorded]:
    """Every message of an MCAP recording, in recorded (file) order."""
    if not path.is_file():
        raise ReplayError(f"{path} does not exist")
    with path.open("rb") as stream:
        try:
            reader = make_reader(stream)
            return [
                Recorded(channel.topic, bytes(message.data))
                for _, channel, message in reader.iter_messages(log_time_order=False)
            ]
        except Exception as exc:  # the mcap reader raises several kinds on a damaged file
            raise ReplayError(f"{path} is not a readable MCAP file: {exc}") from None


def target(only: str, compose_file: Path, recording: list[Recorded]) -> Target:
    """What ``--only`` names: a compose process (its command line's settings), else
    ``SERVICE-ROBOT`` with the service's defaults in the recording's one world."""
    project = (
        compose.load(compose_file) if compose_file.is_file() else compose.Project(processes={})
    )
    processes = project.processes
    if only in processes:
        found = compose.service_command(compose.words(project, only))
        if found is None or found[0] not in BRAINS:
            raise ReplayError(f"{only} runs no brain service ({processes[only].command})")
        service, args = found
    else:
        service, _, robot = only.partition("-")
        if service not in BRAINS or not robot:
            names = ", ".join(sorted(p for p in processes if _runs_brain(project, p)))
            raise ReplayError(
                f"{only!r} is neither a brain process of {compose_file} ({names}) "
                f"nor SERVICE-ROBOT with SERVICE one of {', '.join(BRAINS)}"
            )
        worlds = sorted({r.key.split("/")[1] for r in recording})
        if len(worlds) != 1:
            raise ReplayError(f"the recording holds worlds {worlds}: name a compose process")
        args = ["--world", worlds[0], "--robot", robot]
    settings_cls, _ = BRAINS[service]
    return Target(service, settings_from_args(settings_cls, args, service))


def _runs_brain(project: compose.Project, name: str) -> bool:
    found = compose.service_command(compose.words(project, name))
    return found is not None and found[0] in BRAINS


def description(recording: list[Recorded], world: str, robot: str) -> RobotDescription:
    """The robot's description the recorder stored."""
    key = keys.description(world, robot)
    found = next((r for r in recording if r.key == key), None)
    if found is None:
        raise ReplayError(f"the recording has no description of {robot} in world {world}")
    return decode(found.payload, RobotDescription)


def comparable_key(key: str) -> bool:
    """A key whose messages are compared: in the topic table, and not health."""
    topic = topic_for_key(key)
    return topic is not None and topic.model not in UNCOMPARED


def comparable(key: str, payload: bytes) -> Message:
    """The message on a comparable key as compared: decoded, wall-clock fields zeroed."""
    model = topic_for_key(key).model  # type: ignore[union-attr]
    message = decode(payload, model)
    wall = WALL_CLOCK_FIELDS.get(model)
    return message.model_copy(update=dict.fromkeys(wall, 0.0)) if wall else message


def _same(a: object, b: object) -> bool:
    if isinstance(a, np.ndarray) and isinstance(b, np.ndarray):
        return a.dtype == b.dtype and a.shape == b.shape and a.tobytes() == b.tobytes()
    return a == b


def first_difference(recorded: list[Message], replayed: list[Message]) -> dict[str, Any] | None:
    """Where two message streams first part: the index and the fields that differ there, or
    which stream ends first; None when they are identical."""
    for index, (a, b) in enumerate(zip(recorded, replayed, strict=False)):
        if encode(a) != encode(b):
            fields = [f for f in type(a).model_fields if not _same(getattr(a, f), getattr(b, f))]
            return {"index": index, "fields": fields or ["encoding"]}
    if len(recorded) != len(replayed):
        shorter = "replayed" if len(replayed) < len(recorded) else "recorded"
        return {"index": min(len(recorded), len(replayed)), "ends_first": shorter}
    return None


@contextmanager
def scratch_store(store_dir: Path | None) -> Iterator[Path]:
    """A temporary model store: a copy of ``store_dir``, or an empty one."""
    if store_dir is not None and not store_dir.is_dir():
        raise ReplayError(f"model store {store_dir} is not a folder")
    with tempfile.TemporaryDirectory(prefix="vm-replay-") as tmp:
        work = Path(tmp) / "models"
        if store_dir is None:
            work.mkdir()
        else:
            shutil.copytree(store_dir, work)
        yield work


def _compared_bytes(key: str, payload: bytes) -> bytes:
    return encode(comparable(key, payload)) if comparable_key(key) else payload


def _published_by(service: str, world: str, robot: str, key: str) -> bool:
    """The topic table lets ``service`` of this robot publish on ``key`` (contract 10)."""
    topic = topic_for_key(key)
    return (
        comparable_key(key)
        and service in topic.publishers  # type: ignore[union-attr]
        and robot_of(key) == (world, robot)
    )


def replay(recording: list[Recorded], target: Target, store_dir: Path | None) -> dict[str, Any]:
    """Feed ``target`` its recorded inputs; per output key, the comparison of what it
    published with what was recorded, and ``identical`` for all of them."""
    world, robot = target.settings.world, target.settings.robot
    body = description(recording, world, robot)
    broker = MemoryBroker()
    node = Node(MemoryBus(broker), target.service, robot, world)
    tap = MemoryBus(broker)
    replayed: dict[str, list[bytes]] = defaultdict(list)
    unheard: dict[str, Counter[bytes]] = defaultdict(Counter)
    fed: Counter[str] = Counter()
    feeding = False

    def on_output(key: str, payload: bytes) -> None:
        if not feeding:
            replayed[key].append(payload)
            unheard[key][_compared_bytes(key, payload)] += 1

    with scratch_store(store_dir) as store:
        settings = target.settings.model_copy(update={"store_dir": store})
        BRAINS[target.service][1](node, settings, body)
        inputs = [entry.key for entry in broker.entries["sub"]]
        tap.subscribe(keys.everything(world), on_output)
        try:
            for message in recording:
                if not any(keys.intersects(p, message.key) for p in inputs):
                    continue
                if message.key in unheard:  # a key it writes too: skip what it said itself
                    own = unheard[message.key]
                    said = _compared_bytes(message.key, message.payload)
                    if own[said]:
                        own[said] -= 1
                        continue
                feeding = True
                tap.put(message.key, message.payload)
                feeding = False
                fed[message.key] += 1
                node.drain()
        finally:
            node.close()
            tap.close()
    outputs = sorted(
        {k for k in replayed if comparable_key(k)}
        | {r.key for r in recording if _published_by(target.service, world, robot, r.key)}
    )
    results = {key: _compare(recording, target.service, key, replayed[key]) for key in outputs}
    return {
        "service": target.service,
        "robot": robot,
        "world": world,
        "fed": dict(sorted(fed.items())),
        "outputs": results,
        "identical": bool(results) and all(r["identical"] for r in results.values()),
    }


def _compare(
    recording: list[Recorded], service: str, key: str, payloads: list[bytes]
) -> dict[str, Any]:
    """One output key: counts, identity, where it first differs, and who else may say it."""
    recorded = [comparable(key, r.payload) for r in recording if r.key == key]
    replayed = [comparable(key, p) for p in payloads]
    difference = first_difference(recorded, replayed)
    others = topic_for_key(key).publishers - {service}  # type: ignore[union-attr]
    return {
        "recorded": len(recorded),
        "replayed": len(replayed),
        "identical": difference is None,
        "first_difference": difference,
        "also_published_by": sorted(others),
    }
