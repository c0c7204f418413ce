"""`--robots A,B` takes any two humanoid specs, by name or by file, A the first kicker; anything
else is one line saying what to give."""

from __future__ import annotations

from pathlib import Path

import pytest

from orchestrator.paths import REPO
from orchestrator.rally.pair import DEFAULT, DEFAULT_PAIR, Body, parse
from services.runtime.errors import UserError


def test_the_default_is_hoap1_kicking_to_hoap2() -> None:
    assert parse(DEFAULT) == DEFAULT_PAIR
    assert parse(" hoap2 , hoap1 ") == (Body("hoap2", "hoap2"), Body("hoap1", "hoap1"))


def test_a_spec_file_is_named_by_its_spec_and_kept_as_an_absolute_path(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    text = (REPO / "sim" / "robots" / "hoap1.toml").read_text()
    (tmp_path / "copy.toml").write_text(text.replace('name = "hoap1"', 'name = "hoap3"', 1))
    monkeypatch.chdir(tmp_path)
    first, second = parse("copy.toml,hoap1")
    assert first == Body("hoap3", str(tmp_path / "copy.toml"))
    assert first.entry == f"hoap3={tmp_path / 'copy.toml'}"
    assert second == Body("hoap1", "hoap1")


@pytest.mark.parametrize(
    ("given", "phrase"),
    [
        ("hoap1", "give two robot specs"),
        ("hoap1,hoap2,hoap1", "give two robot specs"),
        ("hoap1,", "give two robot specs"),
        ("hoap1,hoap1", "both are named hoap1"),
        ("hoap1,mobile", "for humanoids, mobile is not"),
        ("hoap1,nope", "no robot spec 'nope'"),
    ],
)
def test_anything_but_two_humanoids_is_refused_in_one_line(given: str, phrase: str) -> None:
    with pytest.raises(UserError, match=phrase) as refused:
        parse(given)
    assert "\n" not in str(refused.value)
