"""A result names its commit, its locked environment and its machine."""

from __future__ import annotations

import hashlib
import re

from orchestrator import provenance


def test_provenance_names_the_commit_the_lock_and_the_machine() -> None:
    found = provenance.provenance()
    assert re.fullmatch(r"([0-9a-f]{40}(\+dirty)?|unknown)", str(found["commit"]))
    lock = hashlib.sha256(provenance.LOCK.read_bytes()).hexdigest()
    assert found["environment_sha256"] == lock
    assert found["cpu"] and isinstance(found["cores"], int) and found["cores"] >= 1
