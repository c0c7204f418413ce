"""Following a robot's learned models: the newest stored version at start, then every newer
announced one, each read once and checked with its codec (contract 6: a restarted brain picks
up what was learned before it, and a model announced again is not read twice)."""

from __future__ import annotations

import logging
from collections.abc import Callable, Mapping
from typing import Any

from schemas import keys
from schemas.learning import ModelAnnouncement
from services.runtime.model_store import ModelStore
from services.runtime.node import Node

log = logging.getLogger("visuomotor")

#: How a model's stored bytes are read (and checked): name → codec.
Codecs = Mapping[str, Callable[[bytes], Any]]


class ModelFollower:
    """Hands each followed model to ``use(name, model)``, newest version only."""

    def __init__(
        self, robot: str, store: ModelStore, codecs: Codecs, use: Callable[[str, Any], None]
    ) -> None:
        self.robot, self.store, self.codecs, self.use = robot, store, codecs, use
        self.versions: dict[str, int] = {}
        """The version in use of each followed model."""

    def load_stored(self) -> None:
        """What the store has already, announced or not."""
        for name, codec in self.codecs.items():
            stored = self.store.latest_announcement(self.robot, name, codec)
            if stored is not None:
                self.on_announcement(stored)

    def on_announcement(self, announcement: ModelAnnouncement) -> None:
        """A followed model newer than the one in use is read and used; others are ignored."""
        name = announcement.model_name
        codec = self.codecs.get(name)
        if codec is None or announcement.version <= self.versions.get(name, 0):
            return
        model = self.store.read(announcement, codec)
        self.versions[name] = announcement.version
        self.use(name, model)
        log.info("%s: %s v%d", self.robot, name, announcement.version)


def follow_models(
    node: Node, store: ModelStore, codecs: Codecs, use: Callable[[str, Any], None]
) -> ModelFollower:
    """Subscribe ``node`` to its robot's announcements, then load what is stored."""
    follower = ModelFollower(node.robot, store, codecs, use)
    node.subscribe(keys.models(node.world, node.robot), ModelAnnouncement, follower.on_announcement)
    follower.load_stored()
    return follower
