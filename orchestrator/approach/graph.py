"""The approach graph in one process on the in-memory bus: sim, vision, learner, selector.

The same service adapters as the compose graph, stepped in turn by one thread, so the
experiment runs deterministically and with no zenoh (tests; ``--in-process``). The sim's
lockstep clock is the count of rounds, not the wall clock: a brain busy for one long round
(the learner training its maps: 9 s on an idle core, more under load, against the sim's 10 s
silent timeout) is not silent, so whether a safe hold comes in between no longer depends on
how loaded the machine is; with the wall clock the same seed gave baselines 0.05–0.1 apart.
"""

from __future__ import annotations

import contextlib
from collections.abc import Iterator
from pathlib import Path

import torch

from services.learner.approach_service import HumanoidLearnerService
from services.runtime import MemoryBroker, MemoryBus, Node
from services.selector.service import SelectorService, SelectorSettings
from services.vision.service import VisionSettings, attach
from sim.service import SimService, SimSettings, build_core

WORLD = "pass"
LAYOUT = "approach"
ROUND_S = 0.001
"""One round on the sim's lockstep clock (its 10 s silent timeout: 10 k rounds)."""


class InProcessGraph:
    """Every service of one robot's approach on one MemoryBroker."""

    def __init__(self, robot: str, seed: int, store_dir: Path) -> None:
        torch.set_num_threads(1)
        broker = MemoryBroker()
        self.nodes: list[Node] = []

        def node(service: str) -> Node:
            made = Node(MemoryBus(broker), service, robot if service != "sim" else "all", WORLD)
            self.nodes.append(made)
            return made

        sim_settings = SimSettings(
            world=WORLD, layout=LAYOUT, robots=[f"{robot}={robot}"], seed=seed
        )
        self.rounds = 0
        self.core = build_core(sim_settings, wall_clock_s=lambda: self.rounds * ROUND_S)
        self.sim = SimService(node("sim"), self.core)
        description = self.core.description(robot)
        attach(
            node("vision"),
            VisionSettings(world=WORLD, robot=robot, store_dir=store_dir),
            description,
        )
        HumanoidLearnerService(node("learner"), WORLD, description, store_dir)
        SelectorService(
            node("selector"),
            SelectorSettings(world=WORLD, robot=robot, store_dir=store_dir),
            description,
        )
        self.orchestrator = node("orchestrator")

    def pump(self) -> None:
        """One round: the sim ticks once if it may, then every service handles what arrived."""
        self.rounds += 1
        self.sim.run_once(wait_s=0.0)
        for node in self.nodes[1:]:
            node.drain()

    def close(self) -> None:
        for node in self.nodes:
            node.close()
        self.core.close()


@contextlib.contextmanager
def in_process(robot: str, seed: int, store_dir: Path) -> Iterator[InProcessGraph]:
    graph = InProcessGraph(robot, seed, store_dir)
    try:
        yield graph
    finally:
        graph.close()
