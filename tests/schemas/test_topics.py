"""The topic table is the one place keys meet models; code elsewhere only calls keys.*()."""

from __future__ import annotations

import ast
import importlib.util
from pathlib import Path
from typing import NamedTuple

from orchestrator.wire import export
from schemas import keys
from schemas.topics import BRAIN_SERVICES, TOPICS, topic_for_key

ROOT = Path(__file__).resolve().parents[2]
CODE_DIRS = ("schemas", "sim", "services", "orchestrator", "benchmarks")
BY_KEY_FUNCTION = {t.key.__name__: t for t in TOPICS}
#: Services that are not brains: their code's folder.
OTHER_SERVICES = {"sim": "sim", "orchestrator": "orchestrator", "benchmark": "benchmarks"}
#: Bus calls that send on their key, and calls that read it.
PUBLISHING = frozenset({"publisher", "serve", "_msg"})
READING = frozenset({"subscribe", "query", "wait_for", "on", "on_request"})


def _python_files() -> list[Path]:
    return [p for d in CODE_DIRS for p in (ROOT / d).rglob("*.py")]


def test_every_topic_is_read_and_written() -> None:
    for topic in TOPICS:
        assert topic.publishers, f"{topic.name} has no publisher"
        assert topic.subscribers, f"{topic.name} has no reader"


def test_patterns_are_distinct_and_resolve_to_their_topic() -> None:
    patterns = [t.pattern for t in TOPICS]
    assert len(set(patterns)) == len(patterns)
    for topic in TOPICS:
        concrete = topic.pattern.replace("*", "x")
        assert topic_for_key(concrete) is topic


def test_no_key_string_is_formatted_outside_schemas_keys() -> None:
    offenders = []
    for path in _python_files():
        if path == ROOT / "schemas" / "keys.py":
            continue
        for node in ast.walk(ast.parse(path.read_text())):
            if not (isinstance(node, ast.Constant) and isinstance(node.value, str)):
                continue
            if node.value.startswith(f"{keys.ROOT}/"):
                offenders.append(f"{path.relative_to(ROOT)}:{node.lineno}")
    assert not offenders, f"key strings outside schemas/keys.py: {offenders}"


class BusCall(NamedTuple):
    """A bus call on a key of ``schemas.keys``, found in the code."""

    where: str
    service: str | None
    """The service whose code makes it (None: shared code, schemas, benchmarks)."""
    method: str
    key: str
    """The key function's name."""
    model: str | None
    """The message model named as the call's second argument, if one is."""


def _service_of(path: Path) -> str | None:
    parts = path.relative_to(ROOT).parts
    if parts[0] == "services":
        return parts[1] if parts[1] != "runtime" and len(parts) > 2 else None
    return parts[0] if parts[0] in ("sim", "orchestrator") else None


def _key_function(arg: ast.expr) -> str | None:
    """``f`` of an argument ``keys.f(...)`` or ``keys.f``."""
    target = arg.func if isinstance(arg, ast.Call) else arg
    if (
        isinstance(target, ast.Attribute)
        and isinstance(target.value, ast.Name)
        and target.value.id == "keys"
    ):
        return target.attr
    return None


def _bus_calls() -> list[BusCall]:
    """Every ``x.<method>(keys.f..., ...)`` with a publishing or reading method."""
    calls = []
    for path in _python_files():
        for node in ast.walk(ast.parse(path.read_text())):
            if not (isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute)):
                continue
            if node.func.attr not in PUBLISHING | READING or not node.args:
                continue
            key = _key_function(node.args[0])
            if key is None:
                continue
            second = node.args[1] if len(node.args) > 1 else None
            typed = isinstance(second, ast.Name) and second.id[:1].isupper()
            where = f"{path.relative_to(ROOT)}:{node.lineno}"
            model = second.id if typed and isinstance(second, ast.Name) else None
            calls.append(BusCall(where, _service_of(path), node.func.attr, key, model))
    return calls


def test_code_uses_each_key_with_its_table_model() -> None:
    """Every typed bus call on a key names the model the table gives that key."""
    calls = [c for c in _bus_calls() if c.model is not None]
    assert calls, "the scan found no typed bus calls"
    wrong = [
        f"{c.where}: {c.method}(keys.{c.key}, {c.model}) but the table says "
        f"{BY_KEY_FUNCTION[c.key].model.__name__ if c.key in BY_KEY_FUNCTION else 'no topic'}"
        for c in calls
        if c.key not in BY_KEY_FUNCTION or BY_KEY_FUNCTION[c.key].model.__name__ != c.model
    ]
    assert not wrong, "\n".join(wrong)


def test_every_service_the_table_names_exists() -> None:
    """A publisher or reader is a brain package in ``services/``, or the sim, the
    orchestrator, the benchmarks, or ``*`` (every service)."""
    for brain in BRAIN_SERVICES:
        assert importlib.util.find_spec(f"services.{brain}") is not None, f"no services.{brain}"
    for folder in OTHER_SERVICES.values():
        assert (ROOT / folder).is_dir(), f"no {folder}/"
    known = BRAIN_SERVICES | set(OTHER_SERVICES) | {"*"}
    for topic in TOPICS:
        unknown = (topic.publishers | topic.subscribers) - known
        assert not unknown, f"{topic.name} names {sorted(unknown)}, which are no services"


def _against_table(methods: frozenset[str], side: str) -> list[str]:
    """Calls of ``methods`` by a service that the table does not list on ``side``."""
    calls = [c for c in _bus_calls() if c.method in methods and c.service is not None]
    assert {"sim", "orchestrator"} <= {c.service for c in calls}, "the scan found too little"
    wrong = []
    for c in calls:
        if c.key not in BY_KEY_FUNCTION:
            continue  # a pattern (keys.everything) or a key the model test reports
        listed = getattr(BY_KEY_FUNCTION[c.key], side)
        if c.service not in listed and "*" not in listed:
            wrong.append(f"{c.where}: {c.service} {c.method}(keys.{c.key}), not in {side}")
    return wrong


def test_what_a_service_publishes_in_code_the_table_lists_it_publishing() -> None:
    """A key a service's code sends on names that service among the key's publishers."""
    wrong = _against_table(PUBLISHING, "publishers")
    assert not wrong, "\n".join(wrong)


def test_what_a_service_reads_in_code_the_table_lists_it_reading() -> None:
    """A key a service's code reads names that service among the key's readers."""
    wrong = _against_table(READING, "subscribers")
    assert not wrong, "\n".join(wrong)


def test_the_published_wire_guide_is_what_the_code_exports(tmp_path: Path) -> None:
    """docs/schemas/ (WIRE.md, the JSON Schemas) is what the models export (`make schemas`)."""
    written = export(tmp_path)
    published = Path(__file__).resolve().parents[2] / "docs" / "schemas"
    assert sorted(p.name for p in written) == sorted(p.name for p in published.iterdir())
    for path in written:
        assert path.read_text() == (published / path.name).read_text(), path.name
