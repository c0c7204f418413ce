"""The lockstep waits on what it guarantees, not on delivery timing: a bus that delays every
message and interleaves the senders at random (each sender's messages in order, as over one
zenoh link) gives the same models and episodes as the in-process graph."""

from __future__ import annotations

import hashlib
import random
from collections import defaultdict, deque
from collections.abc import Callable
from functools import partial
from pathlib import Path
from typing import cast

import numpy as np

from orchestrator.sketch.experiment import Experimenter, Start
from orchestrator.sketch.phases import pursuit_start
from orchestrator.sketch.run import ROBOT, WORLD, SketchGraph
from services.runtime import MemoryBroker, MemoryBus, Node
from services.runtime.bus import SampleCallback

SEED = 4


class Shuffler:
    """Holds deliveries per sender and lets them through in a random interleaving, late."""

    def __init__(self, seed: int) -> None:
        self.rng = random.Random(seed)
        self.queues: defaultdict[int, deque[Callable[[], None]]] = defaultdict(deque)

    def hold(self, sender: int, deliver: Callable[[], None]) -> None:
        self.queues[sender].append(deliver)

    def release_some(self) -> None:
        """Deliver a random number of held messages, each from a random sender's head."""
        while any(self.queues.values()) and self.rng.random() < 0.8:
            sender = self.rng.choice([s for s, q in self.queues.items() if q])
            self.queues[sender].popleft()()


class ShuffledBus(MemoryBus):
    """A MemoryBus whose samples wait in the shuffler instead of arriving at once."""

    def __init__(self, broker: MemoryBroker, shuffler: Shuffler) -> None:
        super().__init__(broker)
        self.shuffler = shuffler

    def put(self, key: str, payload: bytes) -> None:
        for sub in self.broker.matching("sub", key):
            target = cast(SampleCallback, sub.target)  # a "sub" entry's target
            self.shuffler.hold(id(self), partial(target, key, bytes(payload)))


class ShuffledGraph(SketchGraph):
    """The sketch's in-process graph on the shuffling bus."""

    def __init__(self, run_dir: Path, seed: int, shuffler: Shuffler) -> None:
        self.shuffler = shuffler
        super().__init__(run_dir, seed)

    def node(self, service: str, robot: str) -> Node:
        made = Node(ShuffledBus(self.broker, self.shuffler), service, robot, self.world)
        made.ready()
        self.nodes.append(made)
        return made

    def pump(self) -> None:
        self.shuffler.release_some()
        super().pump()


class OnZenoh:
    """The experimenter's node on a zenoh graph, shaped like an in-process graph for ``_run``."""

    def __init__(self, node: Node, store_dir: Path) -> None:
        self.orchestrator, self.store_dir = node, store_dir
        self.pump = None

    def close(self) -> None:
        """The zenoh graph's context closes it."""


def short_run(graph: SketchGraph | OnZenoh) -> tuple[list[tuple[object, ...]], dict[str, str]]:
    """A short stage 1, two pursuit episodes and a save: the episodes and every stored file."""
    try:
        ex = Experimenter(graph.orchestrator, WORLD, ROBOT, pump=graph.pump)
        ex.wander(Start((-1.0, 0.0), 0.0), 30, SEED, lambda _: None)
        rng = np.random.default_rng(SEED)
        episodes = [
            ex.episode("pursue", pursuit_start(rng, 0.3), 3.0, True, 0.3, SEED + i)
            for i in range(2)
        ]
        ex.save_models()
    finally:
        graph.close()
    store = graph.store_dir
    models = {
        str(p.relative_to(store)): hashlib.sha256(p.read_bytes()).hexdigest()
        for p in sorted(store.rglob("v*"))
    }
    summary: list[tuple[object, ...]] = [
        (e.outcome, e.actions, e.sim_s, e.trajectory_xy_m[-1], e.modes) for e in episodes
    ]
    return summary, models


def test_delayed_and_interleaved_deliveries_give_the_same_run(tmp_path: Path) -> None:
    plain = short_run(SketchGraph(tmp_path / "plain", SEED))
    shuffled = short_run(ShuffledGraph(tmp_path / "shuffled", SEED, Shuffler(7)))
    assert len(plain[1]) >= 4, "the basis and both Q-tables were stored"
    assert shuffled == plain
