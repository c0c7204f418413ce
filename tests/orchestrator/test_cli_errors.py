"""Every user mistake found on the command line ends with one line saying what is wrong (and
how to fix it) and a non-zero exit, never a traceback."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from orchestrator.zenoh_graph import free_port

BIN = Path(sys.executable).parent
CLI = [str(BIN / "visuomotor")]
PY = [sys.executable, "-m"]
ZENOH = Path(__file__).resolve().parents[2] / "compose" / "zenoh"


def _cases(tmp: Path) -> dict[str, tuple[list[str], str]]:
    """Case → (command line, a phrase its one-line message must hold), files in ``tmp``."""
    missing = str(tmp / "missing")
    return {
        "unknown process": ([*CLI, "up", "--only", "nope"], "no process nope"),
        "swap without =": ([*CLI, "up", "--swap", "vision-mobile"], "NAME=COMMAND"),
        "missing compose file": ([*CLI, "up", "-f", f"{missing}.yaml"], "No such file"),
        "no router": ([*CLI, "health"], "no zenoh router at"),
        "missing zenoh config": (
            [*CLI, "topics", "--zenoh-config", f"{missing}.json5"],
            "does not exist",
        ),
        "unknown robot": ([*CLI, "eval", "approach", "--robot", "nope"], "no robot spec 'nope'"),
        "not a humanoid": ([*CLI, "eval", "approach", "--robot", "mobile"], "for a humanoid"),
        "no learned models": (
            [*CLI, "eval", "pass", "--learned", missing, "--out-dir", str(tmp / "eval")],
            "no models of both robots",
        ),
        "not two robots": ([*CLI, "run", "pass", "--robots", "hoap1"], "give two robot specs"),
        "run dir is a file": (
            [*CLI, "eval", "approach", "--run-dir", str(tmp / "a-file")],
            "is a file",
        ),
        "unknown robot to snap": (
            [*CLI, "snap", str(tmp / "x.png"), "--robot", "nope"],
            "no robot spec",
        ),
        "unknown layout": ([*PY, "sim", "--layout", "nope"], "no world 'nope'"),
        "bad robot spec": ([*PY, "sim", "--robot-spec", str(tmp / "bad.toml")], "Field required"),
        "bad setting value": ([*PY, "services.vision", "--humanoid-grid", "x"], "humanoid_grid"),
        "missing recording": (
            [*CLI, "replay", f"{missing}.mcap", "--only", "vision-mobile"],
            "does not exist",
        ),
        "router given a client's config": (
            [*CLI, "router", "--config", str(ZENOH / "client-lan.json5")],
            "the router takes a router's config",
        ),
        "service given a router's config": (
            [*PY, "services.vision", "--zenoh-config", str(ZENOH / "router-lan.json5")],
            "a service takes a client's config",
        ),
        "attach and in process": (
            [*CLI, "eval", "sketch", "--attach", "--in-process"],
            "pick one",
        ),
    }


CASES = sorted(_cases(Path("unused")))


@pytest.mark.parametrize("case", CASES)
def test_a_mistake_gets_one_line_and_a_non_zero_exit(case: str, tmp_path: Path) -> None:
    """The last line of stderr names the problem; there is no traceback."""
    (tmp_path / "bad.toml").write_text('name = "x"\n')
    (tmp_path / "a-file").write_text("")
    command, phrase = _cases(tmp_path)[case]
    env = dict(os.environ, VM_ZENOH_ENDPOINT=f"tcp/127.0.0.1:{free_port()}")
    env.pop("VM_DEBUG", None)
    done = subprocess.run(command, env=env, capture_output=True, text=True, timeout=60)
    errors = [line for line in done.stderr.splitlines() if not line.startswith("pybullet build")]
    assert done.returncode != 0
    assert "Traceback" not in done.stderr, done.stderr
    assert len(errors) == 1 and phrase in errors[0], done.stderr


def test_a_negative_seed_is_refused_before_anything_starts() -> None:
    """The option's range is checked by the parser: usage help, exit 2."""
    done = subprocess.run(
        [*CLI, "eval", "sketch", "--seed", "-1"], capture_output=True, text=True, timeout=60
    )
    assert done.returncode == 2 and "--seed" in done.stderr and "Traceback" not in done.stderr
