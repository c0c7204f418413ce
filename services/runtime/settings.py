"""The settings every service shares; each service subclasses it with its own env prefix."""

from __future__ import annotations

from pathlib import Path

from pydantic import Field
from pydantic_settings import BaseSettings, SettingsConfigDict


class ServiceSettings(BaseSettings):
    """Fields common to every service; a subclass sets ``env_prefix`` (e.g. ``VM_VISION_``)."""

    model_config = SettingsConfigDict(env_prefix="VM_", extra="forbid")

    world: str = Field(default="default", description="World name: the second key chunk.")
    robot: str = Field(default="none", description="The robot this instance serves.")
    zenoh_config: Path | None = Field(
        default=None,
        description="Zenoh JSON5 config file; unset: $VM_ZENOH_CONFIG, else the loopback client.",
    )
    log_level: str = Field(default="INFO", description="Python logging level.")


class BrainSettings(ServiceSettings):
    """A robot's brain service: it learns its body from the sim's description at start."""

    description_timeout_s: float = Field(
        default=30.0, gt=0.0, description="How long to wait for the sim's robot description."
    )
