"""The model store: versions, checksums, reload of the newest good version, confinement of
announced paths, bounded reads, and bad versions moved aside (never deleted)."""

from __future__ import annotations

import functools
import logging
import os
import time
from collections.abc import Callable
from pathlib import Path

import pytest

from schemas.learning import ModelAnnouncement
from services.models.q_table import QTable
from services.runtime import model_store
from services.runtime.model_store import QUARANTINE, ModelStore, ModelStoreError, read_at_most

ROBOT, MODEL = "mobile", "q_pursue"


def folder(root: Path) -> Path:
    return root / ROBOT / MODEL


def quarantined(root: Path) -> list[str]:
    return sorted(p.name for p in (folder(root) / QUARANTINE).iterdir())


def test_versions_grow_and_the_latest_reloads(tmp_path: Path) -> None:
    store = ModelStore(tmp_path)
    first = store.save(ROBOT, MODEL, b"one")
    second = store.save(ROBOT, MODEL, b"two", metrics={"states": 3.0})
    assert (first.version, second.version) == (1, 2)
    assert ModelStore(tmp_path).latest(ROBOT, MODEL) == b"two"  # a restarted reader
    assert store.read(first) == b"one"
    assert store.read(second, bytes.upper) == b"TWO"
    assert (folder(tmp_path) / "v0001.npz.sha256").read_text().strip() == first.sha256
    assert not [p for p in folder(tmp_path).iterdir() if p.name.startswith(".")]
    assert store.latest(ROBOT, "nothing") is None


def truncate(path: Path) -> None:
    path.write_bytes(path.read_bytes()[:-1])


def flip_a_bit(path: Path) -> None:
    data = bytearray(path.read_bytes())
    data[len(data) // 2] ^= 0x01
    path.write_bytes(bytes(data))


def drop_sidecar(path: Path) -> None:
    path.with_name(path.name + ".sha256").unlink()


def garble_sidecar(path: Path) -> None:
    path.with_name(path.name + ".sha256").write_text("not a checksum\n")


def swap_for_a_fifo(path: Path) -> None:
    path.unlink()
    os.mkfifo(path)


@pytest.mark.parametrize(
    ("spoil", "reason"),
    [
        (truncate, "checksum differs"),
        (flip_a_bit, "checksum differs"),
        (drop_sidecar, "no stored checksum"),
        (garble_sidecar, "sidecar holds no sha256"),
        (swap_for_a_fifo, "not a regular file"),
    ],
)
def test_a_spoiled_newest_version_is_moved_aside_and_the_previous_one_used(
    tmp_path: Path,
    caplog: pytest.LogCaptureFixture,
    spoil: Callable[[Path], None],
    reason: str,
) -> None:
    store = ModelStore(tmp_path)
    store.save(ROBOT, MODEL, b"good model bytes")
    spoil(tmp_path / store.save(ROBOT, MODEL, b"newer model bytes").path)
    with caplog.at_level(logging.ERROR, logger="visuomotor.store"):
        assert store.latest(ROBOT, MODEL) == b"good model bytes"
    [line] = caplog.messages
    assert "mobile/q_pursue/v0002.npz" in line and reason in line
    assert "v0002.npz" in quarantined(tmp_path)
    assert [v for v, _ in store.versions(ROBOT, MODEL)] == [1]
    caplog.clear()
    assert store.latest(ROBOT, MODEL) == b"good model bytes" and not caplog.messages


def test_a_q_table_of_the_wrong_action_count_is_refused_by_its_validator(
    tmp_path: Path, caplog: pytest.LogCaptureFixture
) -> None:
    store = ModelStore(tmp_path)
    store.save(ROBOT, MODEL, QTable(actions=25).to_bytes())
    store.save(ROBOT, MODEL, QTable(actions=9).to_bytes())
    validator = functools.partial(QTable.from_bytes, actions=25)
    with caplog.at_level(logging.ERROR, logger="visuomotor.store"):
        table = store.latest(ROBOT, MODEL, validator)
    assert table is not None and table.actions == 25
    [line] = caplog.messages
    assert "v0002.npz" in line and "9 actions, expected 25" in line
    announcement = store.latest_announcement(ROBOT, MODEL, validator)
    assert announcement is not None and announcement.version == 1
    assert store.read(announcement, validator).q.shape == table.q.shape


def test_nothing_good_left_is_none_and_nothing_is_deleted(tmp_path: Path) -> None:
    store = ModelStore(tmp_path)
    for payload in (b"a", b"b"):
        flip_a_bit(tmp_path / store.save(ROBOT, MODEL, payload).path)
    assert store.latest_announcement(ROBOT, MODEL) is None
    assert quarantined(tmp_path) == [
        "v0001.npz",
        "v0001.npz.sha256",
        "v0002.npz",
        "v0002.npz.sha256",
    ]
    assert store.save(ROBOT, MODEL, b"c").version == 3  # a quarantined number is not reused


def test_a_version_without_a_sidecar_is_trusted_only_when_it_decodes(tmp_path: Path) -> None:
    store = ModelStore(tmp_path)
    drop_sidecar(tmp_path / store.save(ROBOT, MODEL, b"OLD").path)
    new = tmp_path / store.save(ROBOT, MODEL, b"new").path
    drop_sidecar(new)

    def upper_only(payload: bytes) -> bytes:
        if not payload.isupper():
            raise ValueError("lower case")
        return payload

    assert store.latest(ROBOT, MODEL, upper_only) == b"OLD"
    assert quarantined(tmp_path) == ["v0002.npz"]
    assert (folder(tmp_path) / "v0001.npz.sha256").exists()  # adopted: verified from now on
    assert store.latest(ROBOT, MODEL) == b"OLD"


@pytest.fixture
def announced(tmp_path: Path) -> tuple[ModelStore, ModelAnnouncement]:
    store = ModelStore(tmp_path / "store")
    return store, store.save(ROBOT, MODEL, b"model")


def refused(store: ModelStore, announcement: ModelAnnouncement, **change: object) -> str:
    """The error reading ``announcement`` with ``change`` gives, within a quarter second."""
    started = time.monotonic()
    with pytest.raises(ModelStoreError) as error:
        store.read(announcement.model_copy(update=change))
    assert time.monotonic() - started < 0.25
    return str(error.value)


@pytest.mark.parametrize("path", ["/dev/zero", "/etc/passwd"])
def test_an_announced_system_file_is_refused(
    announced: tuple[ModelStore, ModelAnnouncement], path: str
) -> None:
    store, announcement = announced
    assert (
        refused(store, announcement, path=path)
        == f"{path}: an absolute path, not a file in the store"
    )


def test_an_announced_absolute_path_into_the_store_is_refused(
    announced: tuple[ModelStore, ModelAnnouncement],
) -> None:
    store, announcement = announced
    inside = str((store.root / announcement.path).resolve())
    assert "absolute path" in refused(store, announcement, path=inside)


def test_an_announced_path_that_climbs_out_is_refused(
    announced: tuple[ModelStore, ModelAnnouncement], tmp_path: Path
) -> None:
    store, announcement = announced
    (tmp_path / "x").write_bytes(b"model")
    assert refused(store, announcement, path="../x") == "../x: outside the store"
    assert (
        refused(store, announcement, path="mobile/../../x") == "mobile/../../x: outside the store"
    )
    assert "../../x: not in the store" in refused(store, announcement, path="../../x")


@pytest.mark.parametrize("target", ["/dev/zero", "/etc/passwd"])
def test_an_announced_symlink_out_of_the_store_is_refused(
    announced: tuple[ModelStore, ModelAnnouncement], target: str
) -> None:
    store, announcement = announced
    os.symlink(target, folder(store.root) / "v0002.npz")
    message = refused(store, announcement, path="mobile/q_pursue/v0002.npz", version=2)
    assert message == "mobile/q_pursue/v0002.npz: outside the store"


def test_an_announced_file_of_another_model_or_version_is_refused(
    announced: tuple[ModelStore, ModelAnnouncement],
) -> None:
    store, announcement = announced
    assert "not version 2 of mobile/q_pursue" in refused(store, announcement, version=2)
    assert "not version 1 of mobile/q_other" in refused(store, announcement, model_name="q_other")
    sidecar = announcement.path + ".sha256"
    assert "not version 1" in refused(store, announcement, path=sidecar)


def test_a_wrong_announced_checksum_is_refused_and_moves_nothing(
    announced: tuple[ModelStore, ModelAnnouncement],
) -> None:
    store, announcement = announced
    message = refused(store, announcement, sha256="0" * 64)
    assert message == "mobile/q_pursue/v0001.npz: announced checksum is not the stored one"
    assert store.read(announcement) == b"model"


def test_an_announced_file_changed_after_saving_is_refused(
    announced: tuple[ModelStore, ModelAnnouncement],
) -> None:
    store, announcement = announced
    (store.root / announcement.path).write_bytes(b"tampered")
    assert "checksum differs from the one stored" in refused(store, announcement)


def test_an_announced_model_that_does_not_decode_is_refused(
    announced: tuple[ModelStore, ModelAnnouncement],
) -> None:
    store, announcement = announced
    with pytest.raises(ModelStoreError, match=r"v0001\.npz: does not decode \(ValueError: "):
        store.read(announcement, QTable.from_bytes)


def test_a_file_over_the_bound_is_refused(
    announced: tuple[ModelStore, ModelAnnouncement], monkeypatch: pytest.MonkeyPatch
) -> None:
    store, announcement = announced
    monkeypatch.setattr(model_store, "MAX_MODEL_BYTES", 4)
    assert refused(store, announcement).endswith("v0001.npz: 5 bytes, more than 4")
    with pytest.raises(ModelStoreError, match="more than 4"):
        store.save(ROBOT, MODEL, b"12345")


def test_the_read_itself_is_bounded_so_a_device_cannot_be_read_forever() -> None:
    started = time.monotonic()
    fd = os.open("/dev/zero", os.O_RDONLY)
    try:
        with pytest.raises(ModelStoreError, match="/dev/zero: more than 1048576 bytes"):
            read_at_most(fd, 2**20, "/dev/zero")
    finally:
        os.close(fd)
    assert time.monotonic() - started < 0.25
