"""Shared helpers for the sim tests: a core on a layout, and running one command to its end."""

from __future__ import annotations

from collections.abc import Iterator

import pytest

from schemas.commands import PrimitiveCommand, PrimitiveStatus
from sim.core import Outgoing, SimCore
from sim.world import WorldSpec, load_world


class FakeClock:
    """A wall clock the test moves by hand."""

    def __init__(self) -> None:
        self.now_s = 0.0

    def __call__(self) -> float:
        return self.now_s


def run_command(core: SimCore, robot: str, primitive: str, seq: int) -> Outgoing:
    """Send one command and step until its final status; return everything published."""
    out = core.command(PrimitiveCommand(seq=seq, robot=robot, primitive=primitive))
    for _ in range(100_000):
        step = core.step()
        out += step
        if any(isinstance(m, PrimitiveStatus) and m.state != "running" for _, m in step):
            return out
    raise AssertionError("the primitive never finished")


@pytest.fixture
def sketch() -> WorldSpec:
    return load_world("sketch")


@pytest.fixture
def core(sketch: WorldSpec) -> Iterator[SimCore]:
    sim = SimCore(sketch, seed=3, wall_clock_s=FakeClock())
    yield sim
    sim.close()
