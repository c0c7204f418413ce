"""A learning process keeps its running phase in a file the parent shows as a progress bar."""

from __future__ import annotations

from pathlib import Path

from orchestrator.rally.learn import PhaseFile, read_phase


def test_the_newest_task_is_written_and_read_back(tmp_path: Path) -> None:
    path = tmp_path / "hoap1.phase"
    assert read_phase(path) is None
    with PhaseFile(path) as progress:
        progress.add_task("hoap1 babbling", total=None)
        kick = progress.add_task("hoap1 learning to kick", total=30)
        progress.advance(kick, 12)
        progress.refresh()
    assert read_phase(path) == ("hoap1 learning to kick", 12.0, 30.0)
    path.write_text("{not json")
    assert read_phase(path) is None
