"""The contract depends on nothing of ours: no module under schemas/ imports the services, the
sim or the orchestrator, not even inside a function."""

from __future__ import annotations

import ast
from pathlib import Path

SCHEMAS = Path(__file__).resolve().parents[2] / "schemas"
ABOVE = ("services", "sim", "orchestrator")


def _imported(source: str) -> set[str]:
    """Every absolute module an import statement anywhere in ``source`` names."""
    found: set[str] = set()
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Import):
            found |= {alias.name for alias in node.names}
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            found.add(node.module)
    return found


def _above(source: str) -> set[str]:
    return {m for m in _imported(source) if m.split(".")[0] in ABOVE}


def test_the_check_sees_an_import_inside_a_function() -> None:
    source = "def f():\n    from sim.service import SimSettings\n    import orchestrator.wire\n"
    assert _above(source) == {"sim.service", "orchestrator.wire"}


def test_no_schemas_module_imports_services_sim_or_orchestrator() -> None:
    crossings = [
        f"{path.relative_to(SCHEMAS.parent)} imports {module}"
        for path in sorted(SCHEMAS.rglob("*.py"))
        for module in sorted(_above(path.read_text()))
    ]
    assert crossings == []
