"""The one bus adapter of a brain: a core's outputs go out on the keys the topic table gives them.

Every core handler returns a list of outputs: bus messages, which go to the service's
publisher for that message type (the topic table says which keys a service publishes), and
:class:`Stored` models, which are written to the model store and announced on ``models``.
Outputs go out in the order the core returned them, so a model is stored and announced before
the report that says it was learned.
"""

from __future__ import annotations

import inspect
from collections.abc import Callable, Iterable, Sequence
from pathlib import Path
from typing import Any, Protocol, TypeVar

from schemas import keys
from schemas.base import Message
from schemas.commands import PrimitiveCommand, PrimitiveStatus
from schemas.cues import VisionCues
from schemas.learning import ModelAnnouncement
from schemas.tasks import TaskRequest
from schemas.topics import TOPICS
from services.runtime.action_driver import ActionDriver
from services.runtime.model_store import ModelStore
from services.runtime.node import Node, Publisher
from services.runtime.outputs import Output, Stored
from services.runtime.repeats import Repeats

M = TypeVar("M", bound=Message)


class TaskCore(Protocol):
    """A brain core that runs the experimenter's tasks with primitives (learners, agents)."""

    driver: ActionDriver

    @property
    def request(self) -> TaskRequest | None:
        """The task running now, if any."""

    def on_task(self, request: TaskRequest) -> Sequence[Output]: ...
    def on_status(self, status: PrimitiveStatus) -> Sequence[Output]: ...
    def on_cues(self, cues: VisionCues) -> Sequence[Output]: ...


def _robot_keys(service: str) -> dict[type[Message], Callable[[str, str], str]]:
    """Message type → key function of every (world, robot) key ``service`` publishes."""
    routes: dict[type[Message], Callable[[str, str], str]] = {}
    for topic in TOPICS:
        if service not in topic.publishers or topic.queryable:
            continue
        if list(inspect.signature(topic.key).parameters) != ["world", "robot"]:
            continue
        if topic.model in routes:
            raise ValueError(f"{service} publishes {topic.model.__name__} on two keys")
        routes[topic.model] = topic.key
    return routes


class Outbox:
    """Routes a brain core's outputs to its publishers and its model store."""

    def __init__(self, node: Node, store_dir: Path | None = None) -> None:
        self.node = node
        self.store = ModelStore(store_dir) if store_dir is not None else None
        routes = _robot_keys(node.service)
        self.publishers: dict[type[Message], Publisher[Any]] = {
            model: node.publisher(key(node.world, node.robot), model)
            for model, key in routes.items()
        }

    def publisher(self, model: type[M]) -> Publisher[M]:
        """This service's publisher of ``model`` (a ``KeyError`` names a type it may not send)."""
        try:
            return self.publishers[model]
        except KeyError:
            raise KeyError(f"{self.node.service} does not publish {model.__name__}") from None

    def send(self, outputs: Iterable[Output]) -> None:
        """Publish each message and store-and-announce each model, in order."""
        for output in outputs:
            if isinstance(output, Stored):
                self.announce(self._save(output))
            else:
                self.publisher(type(output)).put(output)

    def announce(self, announcement: ModelAnnouncement) -> None:
        """Announce a stored model version on this robot's ``models`` key."""
        self.publisher(ModelAnnouncement).put(announcement)

    def _save(self, stored: Stored) -> ModelAnnouncement:
        if self.store is None:
            raise RuntimeError(f"{self.node.service} has no model store to save into")
        return self.store.save(
            self.node.robot,
            stored.model_name,
            stored.payload,
            ext=stored.ext,
            metrics=stored.metrics,
            stamp_s=self.node.sim_time_s,
        )

    def on(
        self,
        key: Callable[[str, str], str],
        model: type[M],
        handler: Callable[[M], Sequence[Output]],
    ) -> None:
        """Subscribe ``handler`` to this robot's ``key``; what it returns is sent."""
        self.node.subscribe(
            key(self.node.world, self.node.robot), model, lambda m: self.send(handler(m))
        )

    def on_request(
        self,
        key: Callable[[str, str], str],
        model: type[M],
        identity: Callable[[M], tuple[object, ...]],
        handler: Callable[[M], Sequence[Output]],
    ) -> None:
        """Like :meth:`on`, but a request equal to the one before (a resent copy) is dropped."""

        repeats = Repeats()

        def fresh(request: M) -> Sequence[Output]:
            return handler(request) if repeats.fresh(*identity(request)) else []

        self.on(key, model, fresh)

    def run_tasks(self, core: TaskCore) -> None:
        """Feed ``core`` its robot's task requests, statuses and cues; after a handler error,
        resend its last command while a task runs."""
        self.on_request(keys.task, TaskRequest, task_identity, core.on_task)
        self.on(keys.primitive_status, PrimitiveStatus, core.on_status)
        self.on(keys.cues, VisionCues, core.on_cues)
        resend = self.publisher(PrimitiveCommand).put
        self.node.after_error = core.driver.resumer(lambda: core.request is not None, resend)


def task_identity(request: TaskRequest) -> tuple[object, ...]:
    """What makes a task request a new one (a resent copy has the same)."""
    return request.task, request.episode, request.attempt
