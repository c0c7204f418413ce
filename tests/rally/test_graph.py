"""The pass graph of a pair comes from one template: the committed compose file is that template
for hoap1,hoap2, and any other pair's file runs its own names, partners and first kicker."""

from __future__ import annotations

import json
from pathlib import Path

import jsonschema
import yaml

from orchestrator import compose, hosts
from orchestrator.launcher import Launcher
from orchestrator.paths import DEFAULT_COMPOSE
from orchestrator.rally import graph
from orchestrator.rally.pair import DEFAULT_PAIR, Body, Pair
from schemas import acl
from services.behavior.service import BehaviorSettings
from sim.service import SimSettings

SCHEMA = Path(__file__).parents[1] / "orchestrator" / "data" / "process-compose-schema.json"
PAIR: Pair = (Body("hoap3", "/specs/a copy.toml"), Body("hoap1", "hoap1"))


def test_the_committed_compose_file_is_the_template_for_hoap1_and_hoap2() -> None:
    """Else `python -m orchestrator.rally.graph` writes it again from the template."""
    text = DEFAULT_COMPOSE.read_text()
    assert graph.compose_text(text, DEFAULT_PAIR) == text


def test_another_pairs_file_is_valid_and_runs_that_pairs_processes(tmp_path: Path) -> None:
    path = graph.write(PAIR, tmp_path)
    jsonschema.validate(yaml.safe_load(path.read_text()), json.loads(SCHEMA.read_text()))
    project = compose.load(path)
    Launcher(project, only=list(graph.processes(PAIR).values()))
    listed = list(project.processes)
    assert listed[listed.index("sim-pass") :] == list(graph.processes(PAIR).values())
    assert "behavior-hoap3" in listed and "behavior-hoap2" not in listed


def test_the_sim_places_the_pair_in_order_and_each_behavior_knows_its_partner(
    tmp_path: Path,
) -> None:
    project = compose.load(graph.write(PAIR, tmp_path))
    sim = compose.service_settings(project, "sim-pass", SimSettings)
    assert sim.robots == ["hoap3=/specs/a copy.toml", "hoap1=hoap1"] and sim.in_order
    for robot, partner in (("hoap3", "hoap1"), ("hoap1", "hoap3")):
        behavior = compose.service_settings(project, f"behavior-{robot}", BehaviorSettings)
        assert (behavior.robot, behavior.partner, behavior.first_kicker) == (
            robot,
            partner,
            "hoap3",
        )


def test_a_new_robots_services_get_their_own_tokens_and_identities(tmp_path: Path) -> None:
    project = compose.load(graph.write(PAIR, tmp_path))
    assert hosts.token(project, "selector-hoap3") == ("selector", "hoap3", "rally")
    assert acl.parse_identity(acl.identity("selector", "hoap3")) == ("selector", "hoap3")
    assert graph.processes(PAIR)["behavior/hoap3"] == "behavior-hoap3"
