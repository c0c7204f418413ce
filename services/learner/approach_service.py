"""Binds a humanoid's :class:`ApproachBabbler` to the bus and the model store.

Trained maps go to the store as ``approach_maps`` (torch tensors) and the static flows as
``static_flow`` (npz, read by the vision for self-motion compensation); both are announced on
``models``. At start the newest stored versions are announced again, so a restarted learner
serves exactly what it served before (contract 6).
"""

from __future__ import annotations

import logging
from pathlib import Path

import torch

from schemas import keys
from schemas.commands import PrimitiveStatus, RobotDescription
from schemas.cues import VisionCues
from schemas.learning import SelectorDecision
from schemas.tasks import TaskRequest
from services.learner.babbling import ApproachBabbler, Dataset
from services.learner.kicking import KickLearner
from services.learner.trapping import TrapLearner
from services.models.approach_maps import ApproachMaps
from services.models.kick_net import KickNet
from services.models.names import (
    KICK_FLOW_MODEL,
    KICK_MODEL,
    MAPS_MODEL,
    STATIC_FLOW_MODEL,
    TRAP_MODEL,
)
from services.models.static_flow import static_flow_from_bytes
from services.models.trap_predictor import TrapPredictor
from services.runtime.outbox import Outbox
from services.runtime.outputs import Output

log = logging.getLogger("visuomotor.learner")


def dataset_path(store_dir: Path, robot: str) -> Path:
    """Where a robot's babbling records are appended, next to its models."""
    return store_dir / robot / "datasets" / "approach.jsonl"


def attach_humanoid(
    outbox: Outbox, description: RobotDescription, store_dir: Path, train_steps: int = 500
) -> ApproachBabbler:
    """A babbler for ``description`` fed by the outbox's node; the newest stored versions of
    its models are announced again at once."""
    torch.set_num_threads(1)
    robot = description.robot
    core = ApproachBabbler(
        description, Dataset(dataset_path(store_dir, robot)), train_steps=train_steps
    )
    assert outbox.store is not None
    if any(p.module == "kick" for p in description.primitives):
        store = outbox.store
        net = store.latest(robot, KICK_MODEL, KickNet.from_bytes)
        kicks = KickLearner(
            description, net, store.latest(robot, KICK_FLOW_MODEL, static_flow_from_bytes)
        )
        outbox.run_tasks(Watching(core, kicks, TrapLearner(description, core.driver)))
        outbox.on(keys.decision, SelectorDecision, kicks.on_decision)
    else:
        outbox.run_tasks(core)
    validators = {
        STATIC_FLOW_MODEL: static_flow_from_bytes,
        KICK_FLOW_MODEL: static_flow_from_bytes,
        MAPS_MODEL: ApproachMaps.from_bytes,
        KICK_MODEL: KickNet.from_bytes,
        TRAP_MODEL: TrapPredictor.from_bytes,
    }
    for name, validator in validators.items():
        stored = outbox.store.latest_announcement(robot, name, validator)
        if stored is not None:
            outbox.announce(stored)
            log.info("learner: %s v%d", name, stored.version)
    return core


class Watching:
    """The babbler and the trap learner (sharing one driver: whichever runs a task gets the
    statuses and cues), with the kick learner watching every task and frame beside them."""

    def __init__(self, babbler: ApproachBabbler, kicks: KickLearner, traps: TrapLearner) -> None:
        self.babbler, self.kicks, self.traps = babbler, kicks, traps
        self.driver = babbler.driver

    @property
    def request(self) -> TaskRequest | None:
        return self.babbler.request or self.traps.request

    def _acting(self) -> ApproachBabbler | TrapLearner:
        return self.traps if self.traps.request is not None else self.babbler

    def on_task(self, request: TaskRequest) -> list[Output]:
        own = [*self.babbler.on_task(request), *self.traps.on_task(request)]
        return [*own, *self.kicks.on_task(request)]

    def on_status(self, status: PrimitiveStatus) -> list[Output]:
        return [*self._acting().on_status(status), *self.kicks.on_status(status)]

    def on_cues(self, cues: VisionCues) -> list[Output]:
        return [*self._acting().on_cues(cues), *self.kicks.on_cues(cues)]
