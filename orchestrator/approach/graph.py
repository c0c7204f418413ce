"""The approach graph in one process (:mod:`orchestrator.in_process`): sim, vision, learner,
selector of one humanoid."""

from __future__ import annotations

import contextlib
from collections.abc import Iterator
from pathlib import Path

import torch

from orchestrator.in_process import InProcessGraph
from services.learner.approach_service import HumanoidLearnerService
from services.selector.service import SelectorService, SelectorSettings
from services.vision.service import VisionSettings, attach
from sim.service import SimSettings

WORLD = "pass"
LAYOUT = "approach"


class ApproachGraph(InProcessGraph):
    """Every service of one robot's approach on one broker."""

    def __init__(self, robot: str, seed: int, store_dir: Path) -> None:
        torch.set_num_threads(1)
        super().__init__(
            SimSettings(world=WORLD, layout=LAYOUT, robots=[f"{robot}={robot}"], seed=seed)
        )
        description = self.core.description(robot)
        vision = VisionSettings(world=WORLD, robot=robot, store_dir=store_dir)
        self.brain("vision", robot, lambda node: attach(node, vision, description))
        self.brain(
            "learner",
            robot,
            lambda node: HumanoidLearnerService(node, WORLD, description, store_dir),
        )
        selector = SelectorSettings(world=WORLD, robot=robot, store_dir=store_dir)
        self.brain("selector", robot, lambda node: SelectorService(node, selector, description))
        self.orchestrator = self.node("orchestrator", robot)


@contextlib.contextmanager
def in_process(robot: str, seed: int, store_dir: Path) -> Iterator[ApproachGraph]:
    graph = ApproachGraph(robot, seed, store_dir)
    try:
        yield graph
    finally:
        graph.close()
