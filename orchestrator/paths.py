"""Where the repository's own files are, importable at no cost (the CLI's defaults)."""

from __future__ import annotations

from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
DEFAULT_COMPOSE = REPO / "compose" / "process-compose.yaml"
DEFAULT_HOSTS = REPO / "compose" / "hosts.toml"
"""The process graph of every scenario."""
