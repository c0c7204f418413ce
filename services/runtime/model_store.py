"""The model store learners write to (contract 6): atomic, versioned, checksummed.

Layout: ``<root>/<robot>/<model_name>/v<NNNN>.<ext>``, each version beside its sidecar
``v<NNNN>.<ext>.sha256`` (the hex sha256 of the bytes saved). Every file is written to a
temporary file in the same folder, flushed and fsynced, then renamed into place with
``os.replace``; the sidecar goes first, so a reader that sees a version sees its checksum.
Versions are never overwritten and their numbers never reused; the latest is the highest.

What the store hands out is checked: a file is read only if it is a regular file of at most
:data:`MAX_MODEL_BYTES` (the read itself stops there) whose bytes match its sidecar, and, when
the caller gives a validator (bytes → decoded model, raising on bad data), that decodes.
An announcement from the bus may name only a version of its own model inside the store, and
its sha256 must be the stored one; a refusal raises :class:`ModelStoreError`.
On load (:meth:`ModelStore.latest`, :meth:`ModelStore.latest_announcement`) a version that
fails a check is moved into ``quarantine/`` beside it, with one error on the
``visuomotor.store`` log, and the newest good earlier version is used; nothing is deleted.

A version with no sidecar (a store written without checksums) is trusted only if the caller's
validator decodes it; the store then writes its sidecar. Without a validator there is nothing
to check it against, so it counts as bad.
"""

from __future__ import annotations

import hashlib
import logging
import os
import re
import stat
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import TypeVar, overload

from schemas.learning import ModelAnnouncement

#: The largest model file the store reads (and saves).
MAX_MODEL_BYTES = 256 * 2**20
#: The folder, beside a model's versions, that bad versions are moved into.
QUARANTINE = "quarantine"

_VERSION = re.compile(r"^v(\d{4,})\.([A-Za-z0-9]+)$")
_SHA256 = re.compile(r"^[0-9a-f]{64}$")
_SIDECAR = ".sha256"
_SIDECAR_BYTES = 128
_CHUNK = 2**20

log = logging.getLogger("visuomotor.store")

T = TypeVar("T")


class ModelStoreError(ValueError):
    """A model file the store refuses to hand out; the message names the file and why."""


def _one_line(text: str, limit: int = 200) -> str:
    """``text`` on one line of at most ``limit`` characters, for a log line or an error."""
    flat = " ".join(text.split())
    return flat if len(flat) <= limit else flat[: limit - 1] + "…"


def _sidecar(path: Path) -> Path:
    return path.with_name(path.name + _SIDECAR)


def _write_atomic(path: Path, data: bytes) -> None:
    """Write ``data`` to ``path`` so that a reader sees the whole file or none of it."""
    fd, temp = tempfile.mkstemp(dir=path.parent, prefix=".tmp-", suffix=path.suffix)
    try:
        with os.fdopen(fd, "wb") as handle:
            handle.write(data)
            handle.flush()
            os.fsync(handle.fileno())
        os.replace(temp, path)
    except BaseException:
        Path(temp).unlink(missing_ok=True)
        raise


def read_at_most(fd: int, limit: int, name: str) -> bytes:
    """All of ``fd``'s bytes if there are at most ``limit``, else ModelStoreError: the bound
    that holds even when the file behind a checked path was swapped for a device or grew."""
    chunks: list[bytes] = []
    left = limit + 1
    while left > 0:
        chunk = os.read(fd, min(left, _CHUNK))
        if not chunk:
            return b"".join(chunks)
        chunks.append(chunk)
        left -= len(chunk)
    raise ModelStoreError(f"{name}: more than {limit} bytes")


def _read_regular(path: Path, limit: int, name: str) -> bytes:
    """The bytes of the regular file at ``path`` (a symlink there is refused), at most
    ``limit``; the type and size are checked on the opened file, not on the path."""
    try:
        fd = os.open(path, os.O_RDONLY | os.O_NOFOLLOW | os.O_NONBLOCK)
    except OSError as exc:
        raise ModelStoreError(f"{name}: cannot be opened ({exc.strerror})") from exc
    try:
        info = os.fstat(fd)
        if not stat.S_ISREG(info.st_mode):
            raise ModelStoreError(f"{name}: not a regular file")
        if info.st_size > limit:
            raise ModelStoreError(f"{name}: {info.st_size} bytes, more than {limit}")
        return read_at_most(fd, limit, name)
    finally:
        os.close(fd)


def _versions_in(folder: Path) -> list[tuple[int, Path]]:
    """The (version, path) of the version files in ``folder``, oldest first."""
    if not folder.is_dir():
        return []
    found = [(_VERSION.match(p.name), p) for p in folder.iterdir()]
    return sorted((int(m[1]), p) for m, p in found if m)


def _decoded(payload: bytes, validator: Callable[[bytes], object] | None, name: str) -> object:
    """The validator's model of ``payload`` (the bytes themselves without one); any failure of
    the validator is bad data."""
    if validator is None:
        return payload
    try:
        return validator(payload)
    except Exception as exc:  # whatever a decoder raises on bad bytes
        raise ModelStoreError(
            f"{name}: does not decode ({type(exc).__name__}: {_one_line(str(exc))})"
        ) from exc


class ModelStore:
    """Versioned, checksummed model files under ``root``."""

    def __init__(self, root: str | Path) -> None:
        self.root = Path(root)

    def _folder(self, robot: str, model_name: str) -> Path:
        return self.root / robot / model_name

    def _name(self, path: Path) -> str:
        return str(path.relative_to(self.root))

    def versions(self, robot: str, model_name: str) -> list[tuple[int, Path]]:
        """Every stored (version, path) in use, oldest first (quarantined ones excluded)."""
        return _versions_in(self._folder(robot, model_name))

    def save(
        self,
        robot: str,
        model_name: str,
        payload: bytes,
        ext: str = "npz",
        metrics: dict[str, float] | None = None,
        stamp_s: float = 0.0,
    ) -> ModelAnnouncement:
        """Write the next version and its sidecar atomically and return its announcement."""
        if not re.fullmatch(r"[A-Za-z0-9]+", ext):
            raise ValueError(f"extension {ext!r}: letters and digits only")
        if len(payload) > MAX_MODEL_BYTES:
            raise ModelStoreError(
                f"{robot}/{model_name}: {len(payload)} bytes, more than {MAX_MODEL_BYTES}"
            )
        folder = self._folder(robot, model_name)
        folder.mkdir(parents=True, exist_ok=True)
        used = _versions_in(folder) + _versions_in(folder / QUARANTINE)
        version = max((v for v, _ in used), default=0) + 1
        path = folder / f"v{version:04d}.{ext}"
        digest = hashlib.sha256(payload).hexdigest()
        _write_atomic(_sidecar(path), f"{digest}\n".encode())
        _write_atomic(path, payload)
        return ModelAnnouncement(
            seq=version,
            stamp_s=stamp_s,
            robot=robot,
            model_name=model_name,
            version=version,
            path=self._name(path),
            sha256=digest,
            metrics=metrics or {},
        )

    def _verified(
        self, path: Path, name: str, validator: Callable[[bytes], object] | None
    ) -> tuple[str, object]:
        """(sha256, decoded model) of a version that passes every check; ModelStoreError
        naming ``name`` otherwise. A version without a sidecar gets one once it decodes."""
        payload = _read_regular(path, MAX_MODEL_BYTES, name)
        digest = hashlib.sha256(payload).hexdigest()
        sidecar = _sidecar(path)
        if not os.path.lexists(sidecar):
            if validator is None:
                raise ModelStoreError(f"{name}: no stored checksum and no validator to decode it")
            value = _decoded(payload, validator, name)
            _write_atomic(sidecar, f"{digest}\n".encode())
            return digest, value
        stored = _read_regular(sidecar, _SIDECAR_BYTES, f"{name}{_SIDECAR}")
        text = stored.decode("ascii", errors="replace").strip()
        if not _SHA256.match(text):
            raise ModelStoreError(f"{name}: its checksum sidecar holds no sha256")
        if text != digest:
            raise ModelStoreError(f"{name}: checksum differs from the one stored at save time")
        return digest, _decoded(payload, validator, name)

    def _locate(self, announcement: ModelAnnouncement) -> Path:
        """The file an announcement names, if it is a version of the announced model inside
        the store; ModelStoreError otherwise."""
        name = announcement.path
        if Path(name).is_absolute():
            raise ModelStoreError(f"{name}: an absolute path, not a file in the store")
        try:
            path = (self.root / name).resolve(strict=True)
        except (OSError, RuntimeError) as exc:  # missing, or a symlink loop
            raise ModelStoreError(f"{name}: not in the store ({_one_line(str(exc))})") from exc
        if not path.is_relative_to(self.root.resolve()):
            raise ModelStoreError(f"{name}: outside the store")
        match = _VERSION.match(path.name)
        folder = self._folder(announcement.robot, announcement.model_name).resolve()
        if path.parent != folder or match is None or int(match[1]) != announcement.version:
            raise ModelStoreError(
                f"{name}: not version {announcement.version} of "
                f"{announcement.robot}/{announcement.model_name}"
            )
        return path

    @overload
    def read(self, announcement: ModelAnnouncement) -> bytes: ...

    @overload
    def read(self, announcement: ModelAnnouncement, validator: Callable[[bytes], T]) -> T: ...

    def read(
        self, announcement: ModelAnnouncement, validator: Callable[[bytes], object] | None = None
    ) -> object:
        """The announced version's bytes, or what ``validator`` decodes from them, after every
        check; ModelStoreError when one fails. A read moves nothing: an announcement is not
        evidence against a stored file."""
        path = self._locate(announcement)
        digest, value = self._verified(path, announcement.path, validator)
        if announcement.sha256 != digest:
            raise ModelStoreError(f"{announcement.path}: announced checksum is not the stored one")
        return value

    def _quarantine(self, path: Path, reason: str) -> None:
        """Move a bad version and its sidecar into ``quarantine/`` beside it, and log why."""
        folder = path.parent / QUARANTINE
        folder.mkdir(exist_ok=True)
        target, copies = folder / path.name, 0
        while os.path.lexists(target) or os.path.lexists(_sidecar(target)):
            copies += 1
            target = folder / f"{path.name}.{copies}"
        try:
            os.replace(path, target)
        except FileNotFoundError:  # another reader moved it first and said why
            return
        if os.path.lexists(_sidecar(path)):
            os.replace(_sidecar(path), _sidecar(target))
        log.error("%s; moved to %s", reason, self._name(target))

    def _newest_good(
        self, robot: str, model_name: str, validator: Callable[[bytes], object] | None
    ) -> tuple[int, Path, str, object] | None:
        """(version, path, sha256, decoded model) of the newest version that passes every
        check, quarantining each newer one that does not; None when none is left."""
        for version, path in reversed(self.versions(robot, model_name)):
            try:
                digest, value = self._verified(path, self._name(path), validator)
            except ModelStoreError as exc:
                self._quarantine(path, str(exc))
                continue
            return version, path, digest, value
        return None

    def latest_announcement(
        self,
        robot: str,
        model_name: str,
        validator: Callable[[bytes], object] | None = None,
    ) -> ModelAnnouncement | None:
        """The newest good version's announcement (metrics are not stored), to announce again
        after a restart; None when nothing good is stored."""
        found = self._newest_good(robot, model_name, validator)
        if found is None:
            return None
        version, path, digest, _ = found
        return ModelAnnouncement(
            seq=version,
            robot=robot,
            model_name=model_name,
            version=version,
            path=self._name(path),
            sha256=digest,
        )

    @overload
    def latest(self, robot: str, model_name: str) -> bytes | None: ...

    @overload
    def latest(self, robot: str, model_name: str, validator: Callable[[bytes], T]) -> T | None: ...

    def latest(
        self, robot: str, model_name: str, validator: Callable[[bytes], object] | None = None
    ) -> object:
        """The newest good version's bytes, or what ``validator`` decodes from them; None when
        nothing good is stored (reload on restart)."""
        found = self._newest_good(robot, model_name, validator)
        return None if found is None else found[3]
