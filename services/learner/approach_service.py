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

from schemas.commands import RobotDescription
from services.learner.babbling import ApproachBabbler, Dataset
from services.models.approach_maps import ApproachMaps
from services.models.names import MAPS_MODEL, STATIC_FLOW_MODEL
from services.models.static_flow import static_flow_from_bytes
from services.runtime.outbox import Outbox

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
    outbox.run_tasks(core)
    assert outbox.store is not None
    validators = {STATIC_FLOW_MODEL: static_flow_from_bytes, MAPS_MODEL: ApproachMaps.from_bytes}
    for name, validator in validators.items():
        stored = outbox.store.latest_announcement(robot, name, validator)
        if stored is not None:
            outbox.announce(stored)
            log.info("learner: %s v%d", name, stored.version)
    return core
