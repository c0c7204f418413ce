"""What produced a result: the commit, the locked environment and the machine, so a figure can be
traced to the code, packages and CPU that made it."""

from __future__ import annotations

import hashlib
import os
import platform
import subprocess
from pathlib import Path

from orchestrator.paths import REPO

LOCK = REPO / "requirements.lock"


def cpu_model() -> str:
    """The CPU's model name (``/proc/cpuinfo``), else what ``platform`` knows."""
    cpuinfo = Path("/proc/cpuinfo")
    if cpuinfo.exists():
        for line in cpuinfo.read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    return platform.processor() or platform.machine()


def commit() -> str:
    """The checkout's commit, ``+dirty`` when tracked files changed; ``unknown`` outside git."""
    try:
        head = _git("rev-parse", "HEAD")
        dirty = _git("status", "--porcelain", "--untracked-files=no")
    except (OSError, subprocess.CalledProcessError):
        return "unknown"
    return head + ("+dirty" if dirty else "")


def _git(*args: str) -> str:
    found = subprocess.run(
        ["git", *args], cwd=REPO, capture_output=True, text=True, check=True, timeout=10
    )
    return found.stdout.strip()


def provenance() -> dict[str, object]:
    """The commit, the lock file's sha256, the CPU, its cores and Python."""
    lock = hashlib.sha256(LOCK.read_bytes()).hexdigest() if LOCK.exists() else "no lock"
    return {
        "commit": commit(),
        "environment_sha256": lock,
        "cpu": cpu_model(),
        "cores": os.cpu_count() or 0,
        "python": platform.python_version(),
    }
