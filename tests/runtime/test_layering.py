"""Brains never import each other (what several use lives in the shared packages
services/models and services/perception, or the runtime), the shared packages import no brain,
and the vision process does not load torch."""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

from schemas.topics import BRAIN_SERVICES

SERVICES = Path(__file__).resolve().parents[2] / "services"
BRAINS = tuple(sorted(BRAIN_SERVICES))
SHARED = ("models", "perception")


def _imports(path: Path) -> set[str]:
    found: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            found |= {alias.name for alias in node.names}
        elif isinstance(node, ast.ImportFrom) and node.module:
            found.add(node.module)
    return found


def _crossings(packages: tuple[str, ...], forbidden: tuple[str, ...]) -> list[str]:
    """Each import by a module of ``packages`` of a package of ``forbidden`` other than its own."""
    return [
        f"{path.relative_to(SERVICES)} imports {module}"
        for package in packages
        for path in (SERVICES / package).rglob("*.py")
        for module in _imports(path)
        if any(module.startswith(f"services.{other}") for other in forbidden if other != package)
    ]


def test_no_brain_imports_another() -> None:
    assert _crossings(BRAINS, BRAINS) == []


def test_no_shared_package_imports_a_brain() -> None:
    assert _crossings(SHARED, BRAINS) == []


def test_the_vision_process_does_not_load_torch() -> None:
    code = "import sys, services.vision.service; print('torch' in sys.modules)"
    loaded = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True
    ).stdout.strip()
    assert loaded == "False"
