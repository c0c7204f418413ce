"""The topic table is the one place keys meet models; code elsewhere only calls keys.*()."""

from __future__ import annotations

import ast
from pathlib import Path

from schemas import keys
from schemas.topics import TOPICS, topic_for_key

ROOT = Path(__file__).resolve().parents[2]
CODE_DIRS = ("schemas", "sim", "services", "orchestrator", "benchmarks")
BY_KEY_FUNCTION = {t.key.__name__: t for t in TOPICS}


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
            is_text = isinstance(node, ast.Constant) and isinstance(node.value, str)
            if is_text and node.value.startswith(f"{keys.ROOT}/"):
                offenders.append(f"{path.relative_to(ROOT)}:{node.lineno}")
    assert not offenders, f"key strings outside schemas/keys.py: {offenders}"


def _typed_calls() -> list[tuple[str, str, str, str]]:
    """(where, method, key function, model) for node.subscribe/publisher(keys.f(...), Model)."""
    calls = []
    for path in _python_files():
        for node in ast.walk(ast.parse(path.read_text())):
            if not (isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute)):
                continue
            if node.func.attr not in ("subscribe", "publisher", "query", "wait_for"):
                continue
            if len(node.args) < 2:
                continue
            key, model = node.args[0], node.args[1]
            if (
                isinstance(key, ast.Call)
                and isinstance(key.func, ast.Attribute)
                and isinstance(key.func.value, ast.Name)
                and key.func.value.id == "keys"
                and isinstance(model, ast.Name)
                and model.id[:1].isupper()
            ):
                where = f"{path.relative_to(ROOT)}:{node.lineno}"
                calls.append((where, node.func.attr, key.func.attr, model.id))
    return calls


def test_code_uses_each_key_with_its_table_model() -> None:
    calls = _typed_calls()
    assert calls, "the scan found no typed bus calls"
    wrong = [
        f"{where}: {method}(keys.{fn}, {model}) but the table says "
        f"{BY_KEY_FUNCTION[fn].model.__name__ if fn in BY_KEY_FUNCTION else 'no topic'}"
        for where, method, fn, model in calls
        if fn not in BY_KEY_FUNCTION or BY_KEY_FUNCTION[fn].model.__name__ != model
    ]
    assert not wrong, "\n".join(wrong)
