"""The service processes a test starts in their own process groups, and stopping them."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

VISUOMOTOR = str(Path(sys.executable).with_name("visuomotor"))


def stop_group(
    process: subprocess.Popen[bytes], sig: int = signal.SIGTERM, timeout_s: float = 30.0
) -> None:
    """Signal ``process``'s group, then SIGKILL it when it has not ended in ``timeout_s``."""
    if process.poll() is None:
        os.killpg(process.pid, sig)
    try:
        process.wait(timeout=timeout_s)
    except subprocess.TimeoutExpired:
        os.killpg(process.pid, signal.SIGKILL)
        process.wait()


@contextmanager
def visuomotor_up(
    args: list[str], env: dict[str, str], log: Path, within: list[str] | None = None
) -> Iterator[subprocess.Popen[bytes]]:
    """``visuomotor up ARGS`` in its own process group, its output in ``log`` (``within``: a
    prefix such as ``ip netns exec NS``), stopped at the end."""
    with log.open("w") as out:
        proc = subprocess.Popen(
            [*(within or []), VISUOMOTOR, "up", *args],
            env=env,
            stdout=out,
            stderr=subprocess.STDOUT,
            start_new_session=True,
        )
        try:
            yield proc
        finally:
            stop_group(proc)


def hosts_file(folder: Path, split: dict[str, list[str]], routers: dict[str, str]) -> Path:
    """A hosts file: each host's processes (``split``) and its router's endpoint."""
    lines = []
    for name, processes in split.items():
        quoted = ", ".join(f'"{p}"' for p in processes)
        lines += [f"[hosts.{name}]", f'router = "{routers[name]}"', f"processes = [{quoted}]"]
    path = folder / "hosts.toml"
    path.write_text("\n".join(lines) + "\n")
    return path
