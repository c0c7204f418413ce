"""The subset of process-compose's YAML format the built-in launcher understands.

The file stays in process-compose's own format (tests validate it against the published
schema), so ``process-compose -f compose/process-compose.yaml up`` runs the same graph where
process-compose is installed. Fields the launcher does not implement are reported, not fatal.
"""

from __future__ import annotations

import logging
import os
import re
import shlex
from collections.abc import Mapping
from pathlib import Path
from typing import Literal, TypeVar

import yaml
from pydantic import BaseModel, ConfigDict, Field
from pydantic_settings import BaseSettings

from services.runtime.entry import settings_from_args

log = logging.getLogger(__name__)


S = TypeVar("S", bound=BaseSettings)
_VAR = re.compile(r"\$\{(\w+)(?::-([^}]*))?\}")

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


def variables(pairs: list[str]) -> dict[str, str]:
    """An ``environment`` list (``NAME=value`` items) as a mapping."""
    return dict(pair.split("=", 1) for pair in pairs)


def words(project: Project, name: str, env: Mapping[str, str] | None = None) -> list[str]:
    """Process ``name``'s command as words, its ``${VAR:-default}`` expanded as the launcher's
    bash does: this process's environment, then ``env``, then the file's ``environment``."""
    process = project.processes[name]
    values = {
        **os.environ,
        **(env or {}),
        **variables(project.environment),
        **variables(process.environment),
    }
    return shlex.split(_VAR.sub(lambda m: values.get(m[1]) or m[2] or "", process.command))


def service_command(words: list[str]) -> tuple[str, list[str]] | None:
    """The service a command line runs and its options: ``python -m services.NAME …``,
    ``python -m sim …`` or ``visuomotor NAME …``; None for any other command."""
    if len(words) >= 3 and words[:2] == ["python", "-m"]:
        module = words[2]
        if module == "sim":
            return "sim", words[3:]
        if module.startswith("services.") and module.count(".") == 1:
            return module.removeprefix("services."), words[3:]
        return None
    if len(words) >= 2 and words[0] == "visuomotor":
        return words[1], words[2:]
    return None


def service_settings(
    project: Project, name: str, settings_cls: type[S], env: Mapping[str, str] | None = None
) -> S:
    """The settings process ``name`` runs its service with, parsed by the same command-line
    parser as the service's own entry."""
    found = service_command(words(project, name, env))
    if found is None:
        raise ValueError(f"process {name} runs no service: {project.processes[name].command}")
    service, args = found
    return settings_from_args(settings_cls, args, service)


def with_dependencies(processes: Mapping[str, Process], names: list[str]) -> list[str]:
    """``names`` and every process they depend on, directly or not, in the file's order."""
    wanted, todo = set(), list(names)
    while todo:
        name = todo.pop()
        if name in processes and name not in wanted:
            wanted.add(name)
            todo.extend(processes[name].depends_on)
    return [n for n in processes if n in wanted]
