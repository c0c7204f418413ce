"""The approach graph in one process (:mod:`orchestrator.in_process`): sim, vision, learner,
selector of one humanoid, each with the settings its compose process gives it."""

from __future__ import annotations

import contextlib
from collections.abc import Iterator
from pathlib import Path

import torch

from orchestrator import compose
from orchestrator.in_process import InProcessGraph
from orchestrator.paths import DEFAULT_COMPOSE
from services.learner.service import LearnerSettings
from services.learner.service import attach as attach_learner
from services.selector.service import SelectorService, SelectorSettings
from services.vision.service import VisionSettings, attach
from sim.service import SimSettings

WORLD = "pass"
#: Service → the compose process that runs it for the approaching humanoid.
PROCESSES = {
    "sim": "sim-approach",
    "vision": "vision-approach",
    "learner": "learner-approach",
    "selector": "selector-approach",
}


def variables(
    robot: str, seed: int, store_dir: Path, layout: str = "approach", spec: str = ""
) -> dict[str, str]:
    """The compose variables of one run: the humanoid (and its spec where it is not
    ``sim/robots/<robot>.toml``), the sim's seed and layout, the store."""
    return {
        "VM_SIM_SEED": str(seed),
        "VM_APPROACH_ROBOT": robot,
        "VM_APPROACH_SPEC": spec,
        "VM_APPROACH_STORE_DIR": str(store_dir),
        "VM_APPROACH_LAYOUT": layout,
    }


class ApproachGraph(InProcessGraph):
    """Every service of one robot's approach on one broker."""

    def __init__(
        self,
        robot: str,
        seed: int,
        store_dir: Path,
        layout: str = "approach",
        compose_file: Path = DEFAULT_COMPOSE,
        spec: str = "",
    ) -> None:
        torch.set_num_threads(1)
        project = compose.load(compose_file)
        env = variables(robot, seed, store_dir, layout, spec)

        def settings(service: str, settings_cls: type[compose.S]) -> compose.S:
            return compose.service_settings(project, PROCESSES[service], settings_cls, env)

        super().__init__(settings("sim", SimSettings))
        description = self.core.description(robot)
        vision = settings("vision", VisionSettings)
        self.brain("vision", robot, lambda node: attach(node, vision, description))
        learner = settings("learner", LearnerSettings)
        self.brain("learner", robot, lambda node: attach_learner(node, learner, description))
        selector = settings("selector", SelectorSettings)
        self.brain("selector", robot, lambda node: SelectorService(node, selector, description))
        self.orchestrator = self.node("orchestrator", robot)


@contextlib.contextmanager
def in_process(
    robot: str, seed: int, store_dir: Path, layout: str = "approach", spec: str = ""
) -> Iterator[ApproachGraph]:
    graph = ApproachGraph(robot, seed, store_dir, layout, spec=spec)
    try:
        yield graph
    finally:
        graph.close()
