"""The one topic table: every key, its model, and which services publish and read it.

A service is ``sim``, ``orchestrator`` (the experimenters, probes and ``visuomotor record``,
which reads every key) or a brain in ``services/``; ``benchmark`` is the bus benchmarks.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

from schemas import keys
from schemas.base import Message
from schemas.commands import (
    FixtureAck,
    PrimitiveCommand,
    PrimitiveStatus,
    RobotDescription,
    SimClock,
    SimFixture,
)
from schemas.cues import VisionCues
from schemas.health import DeliveryProbe, ServiceHealth
from schemas.learning import (
    BehaviorSeen,
    BehaviorState,
    ModelAnnouncement,
    ModuleRequest,
    SelectorDecision,
    TeamMessage,
)
from schemas.referee import OverviewImage, RefereeEvent, RefereeState
from schemas.sensors import CameraImage, Proprioception
from schemas.tasks import TaskReport, TaskRequest

#: Services that form a robot's brain; contract 1 limits what they may read.
BRAIN_SERVICES = frozenset({"vision", "learner", "selector", "qlearner", "behavior"})


@dataclass(frozen=True)
class Topic:
    """A key family: its key function, its model, its publishers and subscribers."""

    name: str
    key: Callable[..., str]
    model: type[Message]
    publishers: frozenset[str]
    subscribers: frozenset[str]
    queryable: bool = False

    @property
    def pattern(self) -> str:
        """The key with every variable chunk as ``*``."""
        arity = self.key.__code__.co_argcount
        return self.key(*["*"] * arity)


def _t(name, key, model, pub, sub, queryable=False) -> Topic:  # type: ignore[no-untyped-def]
    return Topic(name, key, model, frozenset(pub), frozenset(sub), queryable)


TOPICS: tuple[Topic, ...] = (
    _t("camera", keys.camera, CameraImage, {"sim"}, {"vision", "orchestrator"}),
    _t("proprio", keys.proprio, Proprioception, {"sim"}, {"orchestrator"}),
    _t(
        "primitive_status",
        keys.primitive_status,
        PrimitiveStatus,
        {"sim"},
        {"vision", "learner", "selector", "qlearner", "orchestrator"},
    ),
    _t("cmd", keys.cmd, PrimitiveCommand, {"selector", "qlearner", "learner"}, {"sim"}),
    _t(
        "description",
        keys.description,
        RobotDescription,
        {"sim"},
        {"vision", "learner", "selector", "qlearner", "behavior", "orchestrator"},
        queryable=True,
    ),
    _t(
        "cues",
        keys.cues,
        VisionCues,
        {"vision"},
        {"learner", "selector", "qlearner", "behavior", "orchestrator"},
    ),
    _t(
        "models",
        keys.models,
        ModelAnnouncement,
        {"learner", "qlearner"},
        {"vision", "selector", "qlearner", "orchestrator"},
    ),
    _t(
        "module_request",
        keys.module_request,
        ModuleRequest,
        {"orchestrator", "behavior"},
        {"selector", "orchestrator"},
    ),
    _t(
        "decision",
        keys.decision,
        SelectorDecision,
        {"selector"},
        {"learner", "behavior", "orchestrator"},
    ),
    _t("behavior_state", keys.behavior_state, BehaviorState, {"behavior"}, {"orchestrator"}),
    _t("behavior_seen", keys.behavior_seen, BehaviorSeen, {"behavior"}, {"selector"}),
    _t("team", keys.team, TeamMessage, {"behavior"}, {"behavior", "orchestrator"}),
    _t("task", keys.task, TaskRequest, {"orchestrator"}, {"learner", "qlearner", "behavior"}),
    _t("task_report", keys.task_report, TaskReport, {"learner", "qlearner"}, {"orchestrator"}),
    _t("clock", keys.clock, SimClock, {"sim"}, {"orchestrator"}),
    _t("fixture", keys.fixture, SimFixture, {"orchestrator"}, {"sim"}),
    _t("fixture_ack", keys.fixture_ack, FixtureAck, {"sim"}, {"orchestrator"}),
    _t("referee_state", keys.referee_state, RefereeState, {"sim"}, {"orchestrator"}),
    _t("referee_event", keys.referee_event, RefereeEvent, {"sim"}, {"orchestrator"}),
    _t("overview", keys.overview, OverviewImage, {"sim"}, {"orchestrator"}),
    _t("health", keys.health, ServiceHealth, {"*"}, {"orchestrator"}, queryable=True),
    _t("doctor", keys.doctor, DeliveryProbe, {"orchestrator"}, {"orchestrator"}),
    _t("bench_small", keys.bench_small, ModuleRequest, {"benchmark"}, {"benchmark"}),
    _t("bench_image", keys.bench_image, CameraImage, {"benchmark"}, {"benchmark"}),
)


def topic_for_key(key: str) -> Topic | None:
    """The topic whose pattern matches a concrete key, if any."""
    return next((t for t in TOPICS if keys.intersects(t.pattern, key)), None)


def all_models() -> list[type[Message]]:
    """Every message model on the bus, once each, in table order."""
    seen: list[type[Message]] = []
    for topic in TOPICS:
        if topic.model not in seen:
            seen.append(topic.model)
    return seen
