"""A humanoid standing still may be cut short by its next command (a walk stays busy), and the
overview camera publishes frames of the whole field at its rate, only while asked to."""

from __future__ import annotations

import numpy as np

from schemas.commands import PrimitiveCommand, PrimitiveStatus
from schemas.referee import OverviewImage
from sim.core import Outgoing, SimCore
from sim.world import load_world
from tests.sim.conftest import FakeClock


def _statuses(out: Outgoing) -> list[tuple[int, str, str]]:
    return [(m.command_seq, m.state, m.reason) for _, m in out if isinstance(m, PrimitiveStatus)]


def _steps(core: SimCore, n: int) -> Outgoing:
    out: Outgoing = []
    for _ in range(n):
        out += core.step()
    return out


def test_a_look_is_cut_short_by_the_next_command_but_a_walk_is_not() -> None:
    core = SimCore(load_world("approach"), seed=0, wall_clock_s=FakeClock())
    robot = next(iter(core.robots))
    try:
        look = PrimitiveCommand(seq=1, robot=robot, primitive="idle", params={"duration": 2.0})
        core.command(look)
        _steps(core, 12)
        walk = PrimitiveCommand(
            seq=2, robot=robot, primitive="forward_walk_left", params={"stride": 0.5, "drift": 0}
        )
        started = _statuses(core.command(walk))
        assert started[0][:2] == (1, "done") and "superseded by command 2" in started[0][2]
        assert started[-1][:2] == (2, "running")
        _steps(core, 12)
        again = PrimitiveCommand(seq=3, robot=robot, primitive="idle", params={"duration": 1.0})
        [(seq, state, reason)] = _statuses(core.command(again))
        assert (seq, state) == (3, "refused") and "busy" in reason
    finally:
        core.close()


def test_the_overview_camera_publishes_at_its_rate_until_its_end() -> None:
    layout = load_world("approach")
    core = SimCore(
        layout, seed=0, wall_clock_s=FakeClock(), overview_period_s=0.1, overview_until_s=0.5
    )
    robot = next(iter(core.robots))
    try:
        core.command(
            PrimitiveCommand(seq=1, robot=robot, primitive="idle", params={"duration": 1.0})
        )
        frames = [m for _, m in _steps(core, 120) if isinstance(m, OverviewImage)]
        assert [f.frame_index for f in frames] == [1, 2, 3, 4, 5], "0.0 to 0.4 s, 0.1 s apart"
        assert frames[0].image.shape == (240, 320, 3) and np.ptp(frames[0].image) > 50
    finally:
        core.close()
    plain = SimCore(layout, seed=0, wall_clock_s=FakeClock())
    try:
        plain.command(
            PrimitiveCommand(seq=1, robot=robot, primitive="idle", params={"duration": 1.0})
        )
        assert not [m for _, m in _steps(plain, 60) if isinstance(m, OverviewImage)]
    finally:
        plain.close()
