"""A running primitive, a look included, is never cut short by the next command (when a command
starts must not depend on when it arrived), and the overview camera publishes frames of the
whole field at its rate, only while asked to."""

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


def test_a_look_is_not_cut_short_by_the_next_command() -> None:
    core = SimCore(load_world("approach"), seed=0, wall_clock_s=FakeClock())
    robot = next(iter(core.robots))
    try:
        look = PrimitiveCommand(seq=1, robot=robot, primitive="idle", params={"duration": 0.5})
        core.command(look)
        _steps(core, 12)
        walk = PrimitiveCommand(
            seq=2, robot=robot, primitive="forward_walk_left", params={"stride": 0.5, "drift": 0}
        )
        [(seq, state, reason)] = _statuses(core.command(walk))
        assert (seq, state) == (2, "refused") and "busy: idle" in reason
        ended = _statuses(_steps(core, 400))
        assert ended == [(1, "done", "")], "the look ran to its end"
        assert _statuses(core.command(walk.model_copy(update={"seq": 3})))[-1][:2] == (
            3,
            "running",
        )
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
