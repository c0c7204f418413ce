"""Stopping the service processes a test starts in their own process groups."""

from __future__ import annotations

import os
import signal
import subprocess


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
