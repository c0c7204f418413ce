"""The golden runs learn the committed bytes (slow: a few minutes), and a changed file is named."""

from __future__ import annotations

import pytest

from orchestrator import golden


def test_the_fixture_names_every_golden_run_and_what_made_it() -> None:
    fixture = golden.load()
    assert set(fixture["scenarios"]) == set(golden.RUNS)
    assert fixture["seed"] == golden.SEED
    assert set(golden.PACKAGES) <= set(fixture["made_with"])
    for files in fixture["scenarios"].values():
        assert files and all(len(sha) == 64 for sha in files.values())


def test_compare_names_a_changed_and_a_missing_file() -> None:
    fixture = {"scenarios": {"sketch": {"a": "1" * 64, "b": "2" * 64}}}
    found = {"sketch": {"a": "1" * 64, "b": "3" * 64, "c": "4" * 64}}
    assert golden.compare(found, fixture) == {"sketch": ["b", "c"]}
    assert golden.compare({"sketch": {"a": "1" * 64}}, fixture) == {"sketch": ["b"]}


@pytest.mark.slow
def test_this_machine_learns_the_golden_bytes() -> None:
    """Fails when a change alters what any scenario learns without updating golden.json in the
    same commit (``python -m orchestrator.golden --write``)."""
    fixture = golden.load()
    differs = golden.compare(golden.learn(seed=golden.SEED), fixture)
    assert not any(differs.values()), differs
