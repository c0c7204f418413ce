"""Lockstep: the sim waits for a silent brain, times out to a safe stop, resumes; one seed gives
one run; bad commands are refused, not executed."""

from __future__ import annotations

import math
from collections.abc import Iterator

import numpy as np
import pytest

from schemas.commands import PrimitiveCommand, PrimitiveStatus
from schemas.referee import RefereeState
from schemas.sensors import CameraImage, Proprioception
from sim.core import Outgoing, SimCore
from sim.lockstep import Lockstep, Phase
from sim.spec import load as load_spec
from sim.world import WorldSpec
from tests.sim.conftest import FakeClock, run_command


def _statuses(out) -> list[PrimitiveStatus]:  # type: ignore[no-untyped-def]
    return [m for _, m in out if isinstance(m, PrimitiveStatus)]


def test_scheduler_waits_then_times_out_then_holds() -> None:
    clock = FakeClock()
    lockstep = Lockstep(clock, silent_timeout_s=2.0, startup_timeout_s=5.0, hold_s=0.5)
    lockstep.register("a")
    lockstep.register("b")
    assert not lockstep.can_advance()
    clock.now_s = 4.9
    assert lockstep.silent() == []
    lockstep.start("a", 1, "go", 0.0)
    lockstep.start("b", 2, "go", 0.0)
    assert lockstep.can_advance()
    assert lockstep.busy_reason("a") is not None
    lockstep.finish("a")
    assert not lockstep.can_advance() and lockstep.robots_in(Phase.WAITING) == ["a"]
    clock.now_s = 6.8
    assert lockstep.silent() == []
    clock.now_s = 6.9
    assert lockstep.silent() == ["a"]
    lockstep.hold("a", 1.0)
    assert lockstep.can_advance() and lockstep.busy_reason("a") is None
    assert not lockstep.hold_over("a", 1.4) and lockstep.hold_over("a", 1.5)


@pytest.fixture
def silent(sketch: WorldSpec) -> Iterator[tuple[SimCore, FakeClock]]:
    """A core that holds a silent brain's robot after 3 s of wall time, for 0.5 s of sim time."""
    clock = FakeClock()
    core = SimCore(sketch, seed=1, wall_clock_s=clock, silent_timeout_s=3.0, hold_s=0.5)
    yield core, clock
    core.close()


def test_the_sim_waits_for_a_silent_brain_times_out_to_stop_and_resumes(
    silent: tuple[SimCore, FakeClock],
) -> None:
    core, clock = silent
    out = run_command(core, "mobile", "qf_qf", 1)
    done = _statuses(out)[-1]
    frames = [m for _, m in out if isinstance(m, CameraImage)]
    assert done.state == "done" and done.last_frame_index == frames[-1].frame_index
    assert frames[-1].last_of_command and not any(f.last_of_command for f in frames[:-1])
    spec = load_spec("mobile")
    per_action = round(spec.controller.params["action_s"] / spec.camera.period_s)
    assert len(frames) == per_action and {f.command_seq for f in frames} == {1}
    assert any(isinstance(m, Proprioception) for _, m in out)
    stopped_at = core.sim_time_s
    for _ in range(50):  # a silent brain: the sim does not advance
        assert core.step() == []
    clock.now_s += 2.9
    assert core.step() == [] and core.sim_time_s == stopped_at
    clock.now_s += 0.2
    out = []
    while not _statuses(out):
        out += core.step()
    timeout = _statuses(out)[-1]
    assert timeout.state == "timeout" and timeout.command_seq == 1
    assert core.sim_time_s - stopped_at == pytest.approx(0.5, abs=1e-6)
    wheel_speeds = core.robots["mobile"].body.joint_state()[1]
    assert np.abs(wheel_speeds).max() < 0.5, "the safe stop stops the wheels"
    resumed = run_command(core, "mobile", "sf_sf", 2)
    assert _statuses(resumed)[-1].state == "done"


def test_a_hold_carries_the_last_command_that_ran_and_a_command_ends_it_silently(
    silent: tuple[SimCore, FakeClock],
) -> None:
    core, clock = silent
    run_command(core, "mobile", "qf_qf", 1)
    refused = core.command(PrimitiveCommand(seq=2, robot="mobile", primitive="nope"))
    assert [s.state for s in _statuses(refused)] == ["refused"]
    clock.now_s += 3.1
    out: Outgoing = []
    while not any(isinstance(m, CameraImage) for _, m in out):
        out += core.step()
    assert not _statuses(out), "a hold begins with no status"
    assert {m.command_seq for _, m in out if isinstance(m, CameraImage)} == {1}
    started = core.command(PrimitiveCommand(seq=3, robot="mobile", primitive="sf_sf"))
    out = list(started)
    while _statuses(out)[-1].state == "running":
        out += core.step()
    assert [(s.command_seq, s.state) for s in _statuses(out)] == [(3, "running"), (3, "done")]


def _trajectory(sketch: WorldSpec, seed: int) -> list[tuple]:
    core = SimCore(sketch, seed=seed, wall_clock_s=FakeClock())
    try:
        rng = np.random.default_rng(7)
        names = [p.name for p in core.description("mobile").primitives]
        states = []
        for seq in range(1, 16):
            out = run_command(core, "mobile", names[int(rng.integers(25))], seq)
            states += [m for _, m in out if isinstance(m, RefereeState)]
        frames = core.robots["mobile"].body.camera_image()
        return [
            (*((b.name, b.x_m, b.y_m, b.yaw_rad) for b in s.bodies), s.stamp_s) for s in states
        ] + [(frames.tobytes(),)]
    finally:
        core.close()


def test_one_seed_gives_one_run(sketch: WorldSpec) -> None:
    first = _trajectory(sketch, seed=5)
    assert len(first) > 20
    assert first == _trajectory(sketch, seed=5)
    moved = {round(state[0][1], 3) for state in first[:-1]}
    assert len(moved) > 5, "the robot moved"


def test_bad_commands_are_refused_not_executed(core: SimCore) -> None:
    body = core.robots["mobile"].body
    before = body.base_pose()[0]
    bad = [
        PrimitiveCommand(seq=1, robot="mobile", primitive="fly"),
        PrimitiveCommand(seq=2, robot="mobile", primitive="qf_qf", params={"speed": 1.0}),
        PrimitiveCommand.model_construct(
            seq=3,
            stamp_s=0.0,
            schema_version=1,
            robot="mobile",
            primitive="qf_qf",
            params={"speed": math.nan},
        ),
        PrimitiveCommand(seq=4, robot="other", primitive="qf_qf"),
    ]
    for command in bad:
        (status,) = _statuses(core.command(command, "mobile"))
        assert status.state == "refused" and status.reason, command
        assert status.command_seq == command.seq
    assert "unknown primitive 'fly'" in _statuses(core.command(bad[0], "mobile"))[0].reason
    assert core.step() == [] and np.allclose(body.base_pose()[0], before)
    core.command(PrimitiveCommand(seq=5, robot="mobile", primitive="qf_qf"))
    (busy,) = _statuses(core.command(PrimitiveCommand(seq=6, robot="mobile", primitive="st_st")))
    assert busy.state == "refused" and "busy" in busy.reason
    assert core.lockstep.slots["mobile"].command_seq == 5
