"""The compose file's mobile-robot processes and their settings, the one description of the
sketch graph: the zenoh graph launches them and the in-process graph and the gym env read them.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

from orchestrator import compose
from orchestrator.paths import DEFAULT_COMPOSE
from services.vision.core import VisionConfig
from services.vision.service import VisionSettings

WORLD, ROBOT = "sketch", "mobile"
#: Service → the compose process that runs it for the mobile robot.
PROCESSES = {
    "sim": "sim-sketch",
    "vision": "vision-mobile",
    "learner": "learner-mobile",
    "qlearner": "qlearner-mobile",
}


def variables(run_dir: Path, seed: int) -> dict[str, str]:
    """The compose variables of one run: the sim's seed and the run's model store."""
    return {"VM_SIM_SEED": str(seed), "VM_SKETCH_STORE_DIR": str(run_dir / "models")}


def settings(
    service: str,
    settings_cls: type[compose.S],
    compose_file: Path = DEFAULT_COMPOSE,
    env: Mapping[str, str] | None = None,
) -> compose.S:
    """The settings the compose file's process of ``service`` runs it with (``env``: a run's
    :func:`variables`)."""
    return compose.service_settings(
        compose.load(compose_file), PROCESSES[service], settings_cls, env
    )


def mobile_vision(compose_file: Path = DEFAULT_COMPOSE) -> VisionConfig:
    """The vision tuning of the mobile robot's vision process."""
    vision = settings("vision", VisionSettings, compose_file)
    return VisionConfig.model_validate(vision, from_attributes=True)
