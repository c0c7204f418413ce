"""Brains never import each other (what several use lives in services/models or the runtime),
and the vision process does not load torch."""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

SERVICES = Path(__file__).resolve().parents[2] / "services"
BRAINS = ("vision", "learner", "selector", "qlearner")


def _imports(path: Path) -> set[str]:
    found: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            found |= {alias.name for alias in node.names}
        elif isinstance(node, ast.ImportFrom) and node.module:
            found.add(node.module)
    return found


def test_no_brain_imports_another() -> None:
    crossings = [
        f"{path.relative_to(SERVICES)} imports {module}"
        for brain in BRAINS
        for path in (SERVICES / brain).rglob("*.py")
        for module in _imports(path)
        if any(module.startswith(f"services.{other}") for other in BRAINS if other != brain)
    ]
    assert crossings == []


def test_the_vision_process_does_not_load_torch() -> None:
    code = "import sys, services.vision.service; print('torch' in sys.modules)"
    loaded = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True
    ).stdout.strip()
    assert loaded == "False"
