"""Every compose file is valid process-compose YAML and loads in the built-in launcher."""

from __future__ import annotations

import json
from pathlib import Path

import jsonschema
import pytest
import yaml

from orchestrator import compose
from orchestrator.launcher import Launcher

ROOT = Path(__file__).resolve().parents[2]
SCHEMA = Path(__file__).parent / "data" / "process-compose-schema.json"
COMPOSE_FILES = sorted((ROOT / "compose").glob("*.yaml"))


def test_there_is_a_compose_file() -> None:
    """The main compose file is among the files the other tests check."""
    assert ROOT / "compose" / "process-compose.yaml" in COMPOSE_FILES


@pytest.mark.parametrize("path", COMPOSE_FILES, ids=lambda p: p.name)
def test_valid_against_process_compose_schema(path: Path) -> None:
    """Each compose file validates against process-compose's own JSON schema."""
    schema = json.loads(SCHEMA.read_text())
    jsonschema.validate(yaml.safe_load(path.read_text()), schema)


@pytest.mark.parametrize("path", COMPOSE_FILES, ids=lambda p: p.name)
def test_loads_in_the_launcher(path: Path) -> None:
    """Each compose file loads in the built-in launcher and defines the router."""
    launcher = Launcher(compose.load(path))
    assert "router" in launcher.runs
