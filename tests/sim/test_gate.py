"""The experimenter's gate and the brains' attendance: the world stands still while the
experimenter decides, and a live brain is waited for however long it takes."""

from __future__ import annotations

import math

from schemas.commands import FixtureAck, PrimitiveCommand, PrimitiveStatus, SimFixture
from schemas.referee import RefereeState
from sim.core import Outgoing, SimCore
from sim.lockstep import Attendance
from sim.world import WorldSpec
from tests.sim.conftest import FakeClock


def _statuses(out: Outgoing) -> list[tuple[int, str]]:
    return [(m.command_seq, m.state) for _, m in out if isinstance(m, PrimitiveStatus)]


def _fixture(core: SimCore, action: str, seq: int) -> Outgoing:
    out = core.fixture(SimFixture(seq=seq, action=action, target="mobile"))  # type: ignore[arg-type]
    assert [m.ok for _, m in out if isinstance(m, FixtureAck)] == [True]
    return out


def _cmd(seq: int) -> PrimitiveCommand:
    return PrimitiveCommand(seq=seq, robot="mobile", primitive="qf_qf")


def _until_done(core: SimCore) -> Outgoing:
    out: Outgoing = []
    while not any(state == "done" for _, state in _statuses(out)):
        step = core.step()
        assert step, "the sim stopped while a primitive ran"
        out += step
    return out


def test_a_gated_command_waits_queued_until_released(core: SimCore) -> None:
    _fixture(core, "gate_robot", 1)
    assert _statuses(core.command(_cmd(1))) == [(1, "queued")]
    before = core.sim_time_s
    for _ in range(20):
        assert core.step() == []
    assert core.sim_time_s == before, "the world stands still while the command waits"
    assert _statuses(_fixture(core, "release_robot", 2)) == [(1, "running")]
    ended = _until_done(core)
    states = [m for _, m in ended if isinstance(m, RefereeState)]
    done_at = next(i for i, (_, m) in enumerate(ended) if isinstance(m, PrimitiveStatus))
    assert states and math.isclose(states[-1].stamp_s, core.sim_time_s)
    assert ended.index(next((k, m) for k, m in ended if m is states[-1])) < done_at, (
        "the ground truth of the primitive's end comes before its status"
    )
    assert _statuses(core.command(_cmd(2))) == [(2, "queued")], "each command waits again"


def test_a_release_before_the_command_lets_it_start_at_once(core: SimCore) -> None:
    _fixture(core, "gate_robot", 1)
    _fixture(core, "release_robot", 2)
    assert _statuses(core.command(_cmd(1))) == [(1, "running")]
    _until_done(core)
    assert _statuses(core.command(_cmd(2))) == [(2, "queued")]


def test_placing_the_robot_or_a_newer_command_cancels_the_queued_one(core: SimCore) -> None:
    _fixture(core, "gate_robot", 1)
    core.command(_cmd(1))
    assert _statuses(core.command(_cmd(2))) == [(1, "refused"), (2, "queued")]
    placed = core.fixture(SimFixture(seq=2, action="place_robot", target="mobile"))
    assert _statuses(placed) == [(2, "refused")]
    assert _statuses(_fixture(core, "release_robot", 3)) == []
    assert _statuses(core.command(_cmd(3))) == [(3, "running")]


def test_ungating_starts_the_queued_command(core: SimCore) -> None:
    _fixture(core, "gate_robot", 1)
    core.command(_cmd(1))
    assert _statuses(_fixture(core, "ungate_robot", 2)) == [(1, "running")]
    _until_done(core)
    assert _statuses(core.command(_cmd(2))) == [(2, "running")]


def test_a_live_brain_is_waited_for_and_a_gone_one_held(sketch: WorldSpec) -> None:
    clock = FakeClock()
    attendance = Attendance(clock)
    core = SimCore(sketch, seed=1, wall_clock_s=clock, silent_timeout_s=3.0)
    core.lockstep.attendance = attendance
    try:
        attendance.update("mobile", "qlearner", alive=True)
        core.command(_cmd(1))
        _until_done(core)
        clock.now_s += 1000.0
        assert core.step() == [], "a live brain is never silent, however slow"
        attendance.update("mobile", "qlearner", alive=False)
        clock.now_s += 2.9
        assert core.step() == []
        clock.now_s += 0.2
        assert any(m.kind == "timeout" for _, m in core.step() if hasattr(m, "kind"))
        attendance.update("mobile", "qlearner", alive=True)
        assert attendance.unattended_since("mobile") is None
    finally:
        core.close()


def test_attendance_counts_only_brains_that_came_and_went() -> None:
    clock = FakeClock()
    attendance = Attendance(clock)
    assert attendance.unattended_since("r") == -math.inf, "never had a brain"
    attendance.update("r", "vision", alive=True)
    attendance.update("r", "qlearner", alive=True)
    assert attendance.unattended_since("r") is None
    clock.now_s = 5.0
    attendance.update("r", "qlearner", alive=False)
    assert attendance.unattended_since("r") == 5.0, "one brain of two gone"
    attendance.update("other", "x", alive=False)
    assert attendance.unattended_since("other") == -math.inf
