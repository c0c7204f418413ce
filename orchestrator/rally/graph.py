"""The pass graph of any two robots: the compose file's pass section, the sim and one entry per
brain service of each robot, written once below and filled in for a pair.

The committed compose file's pass section is this text for the default pair (a test holds
them equal; ``python -m orchestrator.rally.graph`` writes it again), and a rally of another
pair runs a copy of the file with its own pair's section in its run folder.
"""

from __future__ import annotations

import shlex
from pathlib import Path

from orchestrator.paths import DEFAULT_COMPOSE
from orchestrator.rally.pair import DEFAULT_PAIR, Pair

SECTION = "  # --- the face-to-face pass"
"""The first line of the pass section; it runs to the end of the file."""
STORE = '"${VM_PASS_STORE_DIR:-runs/pass/models}"'
RESTART = """    availability:
      restart: on_failure
      backoff_seconds: 1
      max_restarts: 20
"""
SIM_DESCRIPTION = (
    "pybullet sim of the pass layout (<first> and <second> face to face, the ball between)"
)
SIM_COMMAND = (
    "python -m sim --world rally --layout pass <robots> --in-order"
    ' --seed "${VM_SIM_SEED:-0}" --overview-hz "${VM_PASS_OVERVIEW_HZ:-5}"'
)
SIM = f"""{SECTION} (the pass paper §2): both humanoids on world "rally", one brain each ------
  # Written for the pair <pair> by orchestrator/rally/graph.py (`run pass --robots A,B` writes
  # its own pair's into its run folder): the sim, then each robot's brain from one template.
  sim-pass:
    description: {SIM_DESCRIPTION}
    command: {SIM_COMMAND}
{RESTART}    depends_on:
      router:
        condition: process_healthy
    readiness_probe:
      exec:
        command: python -m orchestrator.probe alive sim all --world rally
      period_seconds: 1
      timeout_seconds: 5
      failure_threshold: 120
"""
BRAIN = f"""  <service>-<robot>:
    description: <description> of <robot> in the pass
    command: python -m services.<service> --world rally --robot <robot> --store-dir {STORE}<options>
{RESTART}    depends_on:
      sim-pass:
        condition: process_healthy
"""
BRAINS = {
    "vision": ("colour blobs and flow", ""),
    "learner": ("announces its stored maps, kick net, trap predictor and flows", ""),
    "selector": ("approach, kick and trap modules", " --follow-behavior"),
    "behavior": (
        "the module state machine",
        ' --partner <partner> --first-kicker <first> --modules "${VM_PASS_MODULES:-learned}"',
    ),
}
"""Each robot's brain services: what its entry says it does, and its own options."""


def _fill(template: str, **values: str) -> str:
    for name, value in values.items():
        template = template.replace(f"<{name}>", value)
    return template


def section(pair: Pair) -> str:
    """The pass section of the compose file for ``pair`` (the first robot kicks first)."""
    first, second = pair
    robots = " ".join(f"--robots {shlex.quote(body.entry)}" for body in pair)
    pair_names = f"{first.name},{second.name}"
    text = _fill(SIM, pair=pair_names, first=first.name, second=second.name, robots=robots)
    for robot, partner in ((first, second), (second, first)):
        for service, (description, options) in BRAINS.items():
            entry = _fill(BRAIN, service=service, description=description, options=options)
            text += _fill(entry, robot=robot.name, partner=partner.name, first=first.name)
    return text


def compose_text(base: str, pair: Pair) -> str:
    """A compose file's text ``base`` with its pass section written for ``pair``."""
    return base[: base.index(SECTION)] + section(pair)


def processes(pair: Pair) -> dict[str, str]:
    """Liveliness name (``service/robot``) → compose process of the pair's pass graph."""
    brains = {f"{s}/{r.name}": f"{s}-{r.name}" for r in pair for s in BRAINS}
    return {"sim": "sim-pass"} | brains


def write(pair: Pair, folder: Path) -> Path:
    """The repository's compose file with the pair's pass section, in ``folder``."""
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / DEFAULT_COMPOSE.name
    path.write_text(compose_text(DEFAULT_COMPOSE.read_text(), pair))
    return path


def main() -> None:
    """``python -m orchestrator.rally.graph``: the committed compose file written again."""
    DEFAULT_COMPOSE.write_text(compose_text(DEFAULT_COMPOSE.read_text(), DEFAULT_PAIR))


if __name__ == "__main__":
    main()
