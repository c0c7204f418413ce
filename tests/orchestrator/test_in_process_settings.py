"""The in-process sketch graph and the gym env run each service with the settings its compose
process launches it with: the command line as bash expands it, parsed by the service's entry."""

from __future__ import annotations

import importlib
import os
import subprocess
from pathlib import Path

import pytest

from orchestrator import cli, compose
from orchestrator.envs.sketch import SketchEnv
from orchestrator.paths import DEFAULT_COMPOSE
from orchestrator.sketch.processes import PROCESSES, mobile_vision, variables
from orchestrator.sketch.run import SketchGraph
from services.runtime import ServiceSettings
from services.runtime.entry import settings_from_args
from services.vision.core import VisionConfig
from services.vision.service import VisionSettings

SEED = 3


def _edited_compose(tmp_path: Path) -> Path:
    """The compose file with the mobile vision's search widened: a flag no default matches."""
    command = compose.load(DEFAULT_COMPOSE).processes[PROCESSES["vision"]].command
    search = mobile_vision().search_px
    edited = command.replace(f"--search-px {search}", f"--search-px {search + 2}")
    assert edited != command
    path = tmp_path / "process-compose.yaml"
    path.write_text(DEFAULT_COMPOSE.read_text().replace(command, edited))
    return path


def _launched(
    monkeypatch: pytest.MonkeyPatch, compose_file: Path, service: str, env: dict[str, str]
) -> ServiceSettings:
    """What ``service``'s compose process starts it with, given the run's variables ``env``."""
    command = compose.load(compose_file).processes[PROCESSES[service]].command
    printed = subprocess.run(
        ["bash", "-c", f"printf '%s\\0' {command}"],
        env={**os.environ, **env},
        capture_output=True,
        text=True,
        check=True,
    ).stdout
    found = compose.service_command(printed.split("\0")[:-1])
    assert found is not None and found[0] == service
    module_name, settings_name = cli.SERVICES[service]
    settings_cls = getattr(importlib.import_module(module_name), settings_name)
    for name, value in env.items():
        monkeypatch.setenv(name, value)
    return settings_from_args(settings_cls, found[1], service)


def test_the_in_process_graph_runs_what_compose_launches(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Every service's settings, an edited flag included, are the ones compose launches."""
    compose_file = _edited_compose(tmp_path)
    run_dir = tmp_path / "run"
    env = variables(run_dir, SEED)
    graph = SketchGraph(run_dir, SEED, compose_file)
    graph.close()
    launched = {
        service: _launched(monkeypatch, compose_file, service, env) for service in PROCESSES
    }
    assert graph.settings == launched
    vision = graph.settings["vision"]
    assert isinstance(vision, VisionSettings)
    assert vision.search_px == mobile_vision().search_px + 2


def test_the_gym_env_sees_as_the_mobile_vision_process(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """The env's vision has the tuning of the compose file's mobile vision, not the defaults."""
    launched = _launched(monkeypatch, DEFAULT_COMPOSE, "vision", variables(tmp_path, 0))
    env = SketchEnv()
    try:
        assert env.vision.config == VisionConfig.model_validate(launched, from_attributes=True)
        assert env.vision.config != VisionConfig()
    finally:
        env.close()
