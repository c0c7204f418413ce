"""How long the command line and the readiness probes take to start, on this machine.

Each command's ``--help`` is timed (wall seconds, median of ``--repeat`` runs), and the import
of the modules a probe and the CLI load (``python -X importtime``). The compose file's probes
run every second with a 5 s timeout, so a probe must start well inside it. Prints one JSON
object last::

    .venv/bin/python benchmarks/cli_startup.py
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import time
from pathlib import Path

BIN = Path(sys.executable).parent
CLI = str(BIN / "visuomotor")
COMMANDS = {
    "visuomotor --help": [CLI, "--help"],
    "visuomotor up --help": [CLI, "up", "--help"],
    "visuomotor eval sketch --help": [CLI, "eval", "sketch", "--help"],
    "visuomotor eval approach --help": [CLI, "eval", "approach", "--help"],
    "visuomotor health --help": [CLI, "health", "--help"],
    "probe --help": [sys.executable, "-m", "orchestrator.probe", "--help"],
    "python -m sim --help": [sys.executable, "-m", "sim", "--help"],
    "python -m services.vision --help": [sys.executable, "-m", "services.vision", "--help"],
    "python -m services.learner --help": [sys.executable, "-m", "services.learner", "--help"],
}
IMPORTS = ("orchestrator.cli", "orchestrator.probe")


def wall_s(command: list[str], repeat: int) -> float:
    """Median wall seconds of ``command`` over ``repeat`` runs."""
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        subprocess.run(command, capture_output=True, check=True)
        times.append(time.perf_counter() - start)
    return round(statistics.median(times), 3)


def import_s(module: str) -> float:
    """Cumulative import seconds of ``module`` as ``-X importtime`` reports it."""
    done = subprocess.run(
        [sys.executable, "-X", "importtime", "-c", f"import {module}"],
        capture_output=True,
        text=True,
        check=True,
    )
    line = next(row for row in reversed(done.stderr.splitlines()) if row.endswith(f" {module}"))
    return round(int(line.split("|")[1]) / 1e6, 3)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3, help="runs per command")
    args = parser.parse_args()
    result = {
        "wall_s": {name: wall_s(command, args.repeat) for name, command in COMMANDS.items()},
        "import_s": {module: import_s(module) for module in IMPORTS},
    }
    print(json.dumps(result))


if __name__ == "__main__":
    main()
