"""The subset of process-compose's YAML format the built-in launcher understands.

The file stays in process-compose's own format (tests validate it against the published
schema), so ``process-compose -f compose/process-compose.yaml up`` runs the same graph where
process-compose is installed. Fields the launcher does not implement are reported, not fatal.
"""

from __future__ import annotations

import logging
from pathlib import Path
from typing import Literal

import yaml
from pydantic import BaseModel, ConfigDict, Field

log = logging.getLogger(__name__)

Condition = Literal[
    "process_started",
    "process_healthy",
    "process_completed",
    "process_completed_successfully",
    "process_log_ready",
]


class _Loose(BaseModel):
    model_config = ConfigDict(extra="allow")


class Dependency(_Loose):
    condition: Condition = "process_started"


class ExecProbe(_Loose):
    command: str
    working_dir: str | None = None


class Probe(_Loose):
    exec: ExecProbe | None = None
    initial_delay_seconds: int = 0
    period_seconds: int = 1
    timeout_seconds: int = 5
    failure_threshold: int = 3


class Availability(_Loose):
    restart: Literal["always", "on_failure", "exit_on_failure", "no"] = "no"
    backoff_seconds: int = 1
    max_restarts: int = 0
    exit_on_end: bool = False


class Shutdown(_Loose):
    signal: int = 15
    timeout_seconds: int = 10


class Process(_Loose):
    command: str
    description: str = ""
    disabled: bool = False
    working_dir: str | None = None
    environment: list[str] = Field(default_factory=list)
    depends_on: dict[str, Dependency] = Field(default_factory=dict)
    readiness_probe: Probe | None = None
    availability: Availability = Field(default_factory=Availability)
    shutdown: Shutdown = Field(default_factory=Shutdown)


class Project(_Loose):
    version: str = "0.5"
    environment: list[str] = Field(default_factory=list)
    processes: dict[str, Process]


def load(path: Path) -> Project:
    """Parse a compose file; unknown dependencies are an error, unsupported fields a warning."""
    project = Project.model_validate(yaml.safe_load(path.read_text()))
    for name, process in project.processes.items():
        for dep in process.depends_on:
            if dep not in project.processes:
                raise ValueError(f"{path}: process {name} depends on unknown process {dep}")
        if process.model_extra:
            ignored = sorted(process.model_extra)
            log.warning("%s: %s ignored by the built-in launcher", name, ignored)
    return project
