"""The model store learners write to (DESIGN.md contract 6): atomic, versioned, checksummed.

Layout: ``<root>/<robot>/<model_name>/v<NNNN>.<ext>``. A version is written to a temporary file
in the same folder, flushed and fsynced, then renamed into place with ``os.replace``, so a
reader (or a restarted service) sees either the whole file or none. Versions are never
overwritten; the latest is the highest number.
"""

from __future__ import annotations

import hashlib
import os
import re
import tempfile
from pathlib import Path

from schemas.learning import ModelAnnouncement

_VERSION = re.compile(r"^v(\d{4,})\.")


class ModelStore:
    """Versioned model files under ``root``."""

    def __init__(self, root: str | Path) -> None:
        self.root = Path(root)

    def _folder(self, robot: str, model_name: str) -> Path:
        return self.root / robot / model_name

    def versions(self, robot: str, model_name: str) -> list[tuple[int, Path]]:
        """Every stored (version, path), oldest first."""
        folder = self._folder(robot, model_name)
        if not folder.is_dir():
            return []
        found = [(_VERSION.match(p.name), p) for p in folder.iterdir()]
        return sorted((int(m.group(1)), p) for m, p in found if m)

    def save(
        self,
        robot: str,
        model_name: str,
        payload: bytes,
        ext: str = "npz",
        metrics: dict[str, float] | None = None,
        stamp_s: float = 0.0,
    ) -> ModelAnnouncement:
        """Write the next version atomically and return its announcement."""
        folder = self._folder(robot, model_name)
        folder.mkdir(parents=True, exist_ok=True)
        known = self.versions(robot, model_name)
        version = known[-1][0] + 1 if known else 1
        path = folder / f"v{version:04d}.{ext}"
        fd, temp = tempfile.mkstemp(dir=folder, prefix=".tmp-", suffix=f".{ext}")
        try:
            with os.fdopen(fd, "wb") as handle:
                handle.write(payload)
                handle.flush()
                os.fsync(handle.fileno())
            os.replace(temp, path)
        except BaseException:
            Path(temp).unlink(missing_ok=True)
            raise
        return ModelAnnouncement(
            seq=version,
            stamp_s=stamp_s,
            robot=robot,
            model_name=model_name,
            version=version,
            path=str(path.relative_to(self.root)),
            sha256=hashlib.sha256(payload).hexdigest(),
            metrics=metrics or {},
        )

    def read(self, announcement: ModelAnnouncement) -> bytes:
        """The announced file's bytes; ValueError when its checksum does not match."""
        payload = (self.root / announcement.path).read_bytes()
        if hashlib.sha256(payload).hexdigest() != announcement.sha256:
            raise ValueError(f"{announcement.path}: checksum differs from the announcement")
        return payload

    def latest_announcement(self, robot: str, model_name: str) -> ModelAnnouncement | None:
        """The newest stored version's announcement (metrics are not stored), to announce again
        after a restart; None when nothing is stored."""
        known = self.versions(robot, model_name)
        if not known:
            return None
        version, path = known[-1]
        return ModelAnnouncement(
            seq=version,
            robot=robot,
            model_name=model_name,
            version=version,
            path=str(path.relative_to(self.root)),
            sha256=hashlib.sha256(path.read_bytes()).hexdigest(),
        )

    def latest(self, robot: str, model_name: str) -> bytes | None:
        """The newest version's bytes, or None when nothing is stored (reload on restart)."""
        known = self.versions(robot, model_name)
        return known[-1][1].read_bytes() if known else None
