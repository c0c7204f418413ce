"""The model store: versions, checksums, reload of the latest, no partial files."""

from __future__ import annotations

from pathlib import Path

import pytest

from services.runtime.model_store import ModelStore


def test_versions_grow_and_the_latest_reloads(tmp_path: Path) -> None:
    store = ModelStore(tmp_path)
    first = store.save("mobile", "q_pursue", b"one")
    second = store.save("mobile", "q_pursue", b"two", metrics={"states": 3.0})
    assert (first.version, second.version) == (1, 2)
    assert ModelStore(tmp_path).latest("mobile", "q_pursue") == b"two"  # a restarted reader
    assert store.read(first) == b"one"
    assert not [p for p in (tmp_path / "mobile" / "q_pursue").iterdir() if p.name.startswith(".")]
    assert store.latest("mobile", "nothing") is None


def test_a_changed_file_is_refused(tmp_path: Path) -> None:
    store = ModelStore(tmp_path)
    announcement = store.save("mobile", "motion_basis", b"basis")
    (tmp_path / announcement.path).write_bytes(b"tampered")
    with pytest.raises(ValueError, match="checksum"):
        store.read(announcement)
