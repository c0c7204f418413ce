"""SimCore: the world, the bodies, their firmware and the lockstep, with no bus.

Methods take a command or a fixture and return the messages to publish as ``(key, message)``
pairs; ``step`` advances one control tick when the lockstep allows and returns frames,
proprioception, statuses, the clock and referee messages. The bus adapter only publishes them.
Physics runs at 240 Hz and control at 120 Hz.
"""

from __future__ import annotations

import math
import time
from collections import Counter
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import pybullet as pb

from schemas import keys
from schemas.base import Message
from schemas.commands import (
    CameraInfo,
    FixtureAck,
    PrimitiveCommand,
    PrimitiveState,
    PrimitiveStatus,
    RobotDescription,
    SimClock,
    SimFixture,
)
from schemas.referee import OverviewImage, RefereeEvent, RefereeState
from schemas.sensors import CameraImage, Proprioception
from sim import firmware as firmware_registry
from sim import spec as spec_mod
from sim.body import Body
from sim.firmware.base import Firmware
from sim.lockstep import Lockstep, Phase
from sim.overview import OverviewCamera
from sim.referee import Referee
from sim.world import PlacementSpec, World, WorldSpec

PHYSICS_HZ = 240
CONTROL_HZ = 120
PHYSICS_DT_S = 1.0 / PHYSICS_HZ
CONTROL_DT_S = 1.0 / CONTROL_HZ
#: 40 instead of pybullet's 50: 6 % cheaper steps; strides 2 % shorter, turns unchanged (60 random
#: primitives per humanoid compared), no falls.
SOLVER_ITERATIONS = 40
_EPS_S = 1e-9
_GATE_ACTIONS = ("gate_robot", "release_robot", "ungate_robot")

Outgoing = list[tuple[str, Message]]


@dataclass
class _Robot:
    """A robot's body, firmware, description and per-primitive bookkeeping."""

    name: str
    placement: PlacementSpec
    spec: spec_mod.RobotSpec
    body: Body
    firmware: Firmware
    description: RobotDescription
    frame_index: int = -1
    placed: bool = True
    """The next frame is the first since the robot was put where it is."""
    next_frame_sim_s: float = math.inf
    next_proprio_sim_s: float = math.inf
    fallen: bool = False
    queued: PrimitiveCommand | None = None
    """A gated robot's next command, waiting for the experimenter's release."""


class SimCore:
    """The whole simulation, stepped by whoever owns it (the service, a test, a benchmark)."""

    def __init__(
        self,
        world_spec: WorldSpec,
        seed: int = 0,
        world_name: str = "default",
        wall_clock_s: Callable[[], float] = time.monotonic,
        silent_timeout_s: float = 10.0,
        startup_timeout_s: float = 60.0,
        max_primitive_s: float = 20.0,
        hold_s: float = 0.5,
        referee_period_s: float = 0.05,
        gui: bool = False,
        overview_period_s: float = 0.0,
        overview_until_s: float = math.inf,
    ) -> None:
        self.world_spec = world_spec
        self.seed = seed
        self.world_name = world_name
        self.referee_period_s = referee_period_s
        self.overview_period_s = overview_period_s
        """Sim seconds between overview frames; 0: no overview camera."""
        self.overview_until_s = overview_until_s
        self.overview = OverviewCamera() if overview_period_s > 0 else None
        self._next_overview_sim_s = 0.0
        self._overview_frames = 0
        self.client = pb.connect(pb.GUI if gui else pb.DIRECT)
        self.lockstep = Lockstep(
            wall_clock_s, silent_timeout_s, startup_timeout_s, max_primitive_s, hold_s
        )
        self.sim_time_s = 0.0
        self.physics_steps = 0
        self.render_s: list[float] = []
        self._seq: Counter[str] = Counter()
        self.wanted: Callable[[str], bool] = _always
        """Whether anything reads a key (the bus adapter asks its transport): a frame, a
        reading or the clock that nobody reads is not rendered or built, its seq still counts,
        and the world steps the same either way."""
        self._next_referee_sim_s = 0.0
        self.robots: dict[str, _Robot] = {}
        self._build()
        for robot in self.robots:
            self.lockstep.register(robot)

    # --- building ---------------------------------------------------------------------
    def _build(self) -> None:
        c = self.client
        pb.resetSimulation(physicsClientId=c)
        pb.setGravity(0.0, 0.0, -9.81, physicsClientId=c)
        pb.setPhysicsEngineParameter(
            fixedTimeStep=PHYSICS_DT_S,
            numSolverIterations=SOLVER_ITERATIONS,
            deterministicOverlappingPairs=1,
            physicsClientId=c,
        )
        self.world = World(c, self.world_spec, self.seed)
        previous = self.robots
        self.robots = {}
        for placement in self.world_spec.robots:
            spec = previous[placement.name].spec if placement.name in previous else None
            spec = spec or spec_mod.load(placement.spec)
            body = Body(c, spec, PHYSICS_DT_S, placement.xy_m, placement.yaw_rad)
            firmware = firmware_registry.make(body, spec)
            self.robots[placement.name] = _Robot(
                placement.name,
                placement,
                spec,
                body,
                firmware,
                self._describe(placement.name, spec, body, firmware),
            )
            if placement.name in previous:
                self.robots[placement.name].frame_index = previous[placement.name].frame_index
        self.referee = Referee(self.world, {n: r.body for n, r in self.robots.items()})

    def _describe(
        self, name: str, spec: spec_mod.RobotSpec, body: Body, firmware: Firmware
    ) -> RobotDescription:
        cam = spec.camera
        return RobotDescription(
            robot=name,
            spec_name=spec.name,
            body_kind=spec.kind,
            joint_count=len(spec.actuated_joints),
            height_m=body.height_m,
            camera=CameraInfo(
                width_px=cam.width_px,
                height_px=cam.height_px,
                lens_id=cam.lens_id,
                fov_deg=cam.fov_deg,
                period_s=cam.period_s,
                pitch_rad=cam.rpy_rad[1],
                eye_height_m=max(0.0, float(body.camera_pose()[0][2])),
            ),
            primitives=firmware.primitives(),
        )

    def description(self, robot: str) -> RobotDescription:
        """What the robot's brain may know of its body."""
        return self.robots[robot].description

    def close(self) -> None:
        """Disconnect from pybullet."""
        pb.disconnect(self.client)

    # --- messages ---------------------------------------------------------------------
    def _msg(self, key: str, model: type[Message], **fields: Any) -> tuple[str, Message]:
        """A message of the sim's own making, not validated here: every receiver validates
        what it decodes (contract 3), so validating at the source too would pay twice."""
        self._seq[key] += 1
        return key, model.model_construct(seq=self._seq[key], stamp_s=self.sim_time_s, **fields)

    def optional_keys(self) -> list[str]:
        """The keys whose messages are made only when something reads them."""
        w = self.world_name
        per_robot = [k(w, r) for r in self.robots for k in (keys.camera, keys.proprio)]
        return [*per_robot, keys.clock(w), keys.referee_state(w), keys.overview(w)]

    def _unread(self, key: str) -> bool:
        """True (and the key's seq counted) when nothing reads ``key``."""
        if self.wanted(key):
            return False
        self._seq[key] += 1
        return True

    def _status(
        self, robot: str, seq: int, primitive: str, state: PrimitiveState, reason: str = ""
    ) -> tuple[str, Message]:
        r = self.robots.get(robot)
        slot = self.lockstep.slots.get(robot)
        ended = state in ("done", "timeout", "fallen")
        return self._msg(
            keys.primitive_status(self.world_name, robot),
            PrimitiveStatus,
            robot=robot,
            command_seq=seq,
            primitive=primitive,
            state=state,
            reason=reason[:500],
            duration_s=max(0.0, self.sim_time_s - slot.started_sim_s) if slot and ended else 0.0,
            last_frame_index=r.frame_index if r and ended and r.frame_index >= 0 else None,
        )

    def _frame(self, r: _Robot, last: bool) -> Outgoing:
        r.frame_index += 1
        placed, r.placed = r.placed, False
        key = keys.camera(self.world_name, r.name)
        if self._unread(key):
            return []
        started = time.perf_counter()
        image = r.body.camera_image()
        self.render_s.append(time.perf_counter() - started)
        frame = self._msg(
            key,
            CameraImage,
            robot=r.name,
            frame_index=r.frame_index,
            command_seq=self.lockstep.slots[r.name].command_seq,
            last_of_command=last,
            placed=placed,
            lens_id=r.spec.camera.lens_id,
            image=image,
        )
        return [frame]

    def _proprio(self, r: _Robot) -> Outgoing:
        key = keys.proprio(self.world_name, r.name)
        if self._unread(key):
            return []
        angles, velocities = r.body.joint_state()
        forces, cops = r.body.foot_sensors()
        roll, pitch = r.body.roll_pitch_rad()
        reading = self._msg(
            key,
            Proprioception,
            robot=r.name,
            command_seq=self.lockstep.slots[r.name].command_seq,
            joint_angles_rad=angles,
            joint_velocities_rad_s=velocities,
            foot_forces_n=forces.reshape(len(r.body.feet), 4),
            cop_in_foot_m=cops.reshape(len(r.body.feet), 2),
            torso_roll_rad=roll,
            torso_pitch_rad=pitch,
        )
        return [reading]

    def _event(self, kind: str, robot: str = "", detail: str = "", value: float = 0.0):  # type: ignore[no-untyped-def]
        return self._msg(
            keys.referee_event(self.world_name),
            RefereeEvent,
            kind=kind,
            robot=robot,
            detail=detail[:500],
            value=value,
        )

    def referee_state(self) -> tuple[str, Message]:
        """Ground truth now."""
        return self._msg(
            keys.referee_state(self.world_name),
            RefereeState,
            bodies=self.referee.poses(),
            ball_velocity_m_s=self.referee.ball_velocity_m_s(),
        )

    def _overview_frame(self, camera: OverviewCamera) -> Outgoing:
        self._overview_frames += 1
        key = keys.overview(self.world_name)
        if self._unread(key):
            return []
        image = camera.render(self.client)
        return [self._msg(key, OverviewImage, frame_index=self._overview_frames, image=image)]

    # --- commands ---------------------------------------------------------------------
    def command(self, cmd: PrimitiveCommand, robot: str | None = None) -> Outgoing:
        """Start a command, or refuse it with a clear status (the sim keeps running).

        ``robot`` is the robot whose key the command came on; a command naming another robot
        is refused.
        """
        target = robot or cmd.robot
        if target not in self.robots:
            return [self._event("refused", target, f"no robot {target!r} in this world")]
        if cmd.robot != target:
            wrong = f"command names robot {cmd.robot!r} but came on {target!r}'s key"
            return [self._status(target, cmd.seq, cmd.primitive, "refused", wrong)]
        r = self.robots[target]
        refused = r.description.refuse(cmd)
        slot = self.lockstep.slots[target]
        # A running primitive, a look included, keeps the robot busy: when a command starts
        # must not depend on when it arrived (contract 4).
        reason = refused or self.lockstep.busy_reason(target)
        if reason:
            return [self._status(target, cmd.seq, cmd.primitive, "refused", reason)]
        # A newer command replaces a queued one: its brain has moved on (a new task, or a
        # brain restarted after the command it had sent was queued).
        out = self._cancel_queued(r, f"superseded by command {cmd.seq}")
        if slot.gated and not slot.released:
            r.queued = cmd
            return [*out, self._status(target, cmd.seq, cmd.primitive, "queued")]
        return out + self._start(r, cmd)

    def refuse(self, robot: str, seq: int, primitive: str, reason: str) -> Outgoing:
        """Refuse command ``seq`` of ``robot`` that could not be read; nothing else changes."""
        return [self._status(robot, seq, primitive, "refused", reason)]

    def _start(self, r: _Robot, cmd: PrimitiveCommand) -> Outgoing:
        """Run an accepted command now (ending any hold)."""
        slot = self.lockstep.slots[r.name]
        slot.released = False
        if slot.phase is Phase.HOLDING:
            r.firmware.stop()
        r.firmware.start(cmd.primitive, dict(cmd.params))
        self._begin(r, cmd.seq, cmd.primitive)
        return [self._status(r.name, cmd.seq, cmd.primitive, "running")]

    def _gate(self, r: _Robot, action: str) -> Outgoing:
        """The experimenter's gate on a robot's commands (contract 4).

        A gated robot's command waits, queued, until the experimenter releases it; meanwhile
        the world stands still (the robot waits), so the experimenter decides on exactly the
        state at the end of the primitive before, however long it and the bus take.
        """
        slot = self.lockstep.slots[r.name]
        if action == "gate_robot":
            slot.gated = True
            return []
        if action == "ungate_robot":
            slot.gated = False
        queued, r.queued = r.queued, None
        if queued is None:
            slot.released = action == "release_robot"
            return []
        return self._start(r, queued)

    def _cancel_queued(self, r: _Robot, why: str) -> Outgoing:
        """Drop a queued command (the robot was moved instead, or a newer command came)."""
        queued, r.queued = r.queued, None
        if queued is None:
            return []
        return [self._status(r.name, queued.seq, queued.primitive, "refused", f"cancelled: {why}")]

    def _begin(self, r: _Robot, seq: int, primitive: str) -> None:
        self.lockstep.start(r.name, seq, primitive, self.sim_time_s)
        r.next_frame_sim_s = self.sim_time_s + r.spec.camera.period_s
        r.next_proprio_sim_s = self.sim_time_s + r.spec.proprio_period_s

    # --- fixtures ---------------------------------------------------------------------
    def fixture(self, f: SimFixture) -> Outgoing:
        """Apply an experimenter's fixture; answer with an ack (and end interrupted primitives)."""
        out: Outgoing = []
        try:
            if f.action in _GATE_ACTIONS:
                if f.target not in self.robots:
                    raise ValueError(f"no robot {f.target!r} (known: {sorted(self.robots)})")
                out += self._gate(self.robots[f.target], f.action)
            elif f.action != "reset" and not self.world.inside((f.x_m, f.y_m)):
                raise ValueError(f"({f.x_m}, {f.y_m}) is off the field")
            elif f.action == "place_ball":
                self.world.place_ball((f.x_m, f.y_m), 0.0, 0.0)
            elif f.action == "roll_ball":
                self.world.place_ball((f.x_m, f.y_m), f.speed_m_s, f.heading_rad)
            elif f.action == "place_obstacle":
                self.world.place_obstacle(f.target, (f.x_m, f.y_m), f.speed_m_s, f.heading_rad)
            elif f.action == "place_robot":
                if f.target not in self.robots:
                    raise ValueError(f"no robot {f.target!r} (known: {sorted(self.robots)})")
                r = self.robots[f.target]
                out += self._interrupt(r, "place_robot") + self._cancel_queued(r, "place_robot")
                self.lockstep.slots[r.name].released = False
                r.firmware.stop()
                r.body.place((f.x_m, f.y_m), f.yaw_rad)
                r.fallen = False
                r.placed = True
            else:
                for r in self.robots.values():
                    out += self._interrupt(r, "reset") + self._cancel_queued(r, "reset")
                    self.lockstep.slots[r.name].released = False
                self._build()
        except ValueError as exc:
            return [
                *out,
                self._msg(
                    keys.fixture_ack(self.world_name),
                    FixtureAck,
                    fixture_seq=f.seq,
                    ok=False,
                    reason=str(exc),
                ),
            ]
        if f.action in _GATE_ACTIONS:
            return [*out, self._ack(f.seq)]
        # The state before the ack: once the experimenter has its ack, it knows the world.
        out.append(self.referee_state())
        out.append(self._event("fixture", f.target, f.action))
        out.append(self._ack(f.seq))
        return out

    def _ack(self, fixture_seq: int) -> tuple[str, Message]:
        return self._msg(
            keys.fixture_ack(self.world_name), FixtureAck, fixture_seq=fixture_seq, ok=True
        )

    def _interrupt(self, r: _Robot, why: str) -> Outgoing:
        """End a running primitive or hold early, with its last frame and a done status."""
        slot = self.lockstep.slots[r.name]
        if slot.phase is Phase.WAITING:
            return []
        out = self._frame(r, last=True) + self._proprio(r)
        state: PrimitiveState = "timeout" if slot.phase is Phase.HOLDING else "done"
        out.append(self._status(r.name, slot.command_seq, slot.primitive, state, why))
        self.lockstep.finish(r.name)
        return out

    # --- time -------------------------------------------------------------------------
    def advance_physics(self) -> None:
        """The physics of one control period, and the sim clock with it."""
        for _ in range(PHYSICS_HZ // CONTROL_HZ):
            pb.stepSimulation(physicsClientId=self.client)
            self.world.advance(PHYSICS_DT_S)
            self.physics_steps += 1
        self.sim_time_s += CONTROL_DT_S

    def step(self) -> Outgoing:
        """One control tick if every robot has something running; else handle silent brains.

        Returns nothing when the sim must keep waiting for a brain.
        """
        out: Outgoing = []
        for robot in self.lockstep.silent():
            r = self.robots[robot]
            r.firmware.stop()
            self.lockstep.hold(robot, self.sim_time_s)
            r.next_frame_sim_s = self.sim_time_s + r.spec.camera.period_s
            r.next_proprio_sim_s = self.sim_time_s + r.spec.proprio_period_s
            out.append(self._event("timeout", robot, "brain silent: holding a safe stop"))
        if not self.lockstep.can_advance():
            return out
        finished: dict[str, tuple[PrimitiveState, str]] = {}
        for name, r in self.robots.items():
            slot = self.lockstep.slots[name]
            if slot.phase is Phase.RUNNING and r.firmware.tick(CONTROL_DT_S):
                finished[name] = ("done", "")
        self.advance_physics()
        for name, r in self.robots.items():
            slot = self.lockstep.slots[name]
            if name in finished:
                continue
            if not r.fallen and r.firmware.fallen():
                r.fallen = True
                r.firmware.stop()
                out.append(self._event("fall", name, slot.primitive, r.body.tilt_rad()))
                finished[name] = ("fallen", f"fell during {slot.primitive}")
            elif self.lockstep.overran(name, self.sim_time_s):
                r.firmware.stop()
                finished[name] = ("timeout", f"ran past {self.lockstep.max_primitive_s} s")
            elif self.lockstep.hold_over(name, self.sim_time_s):
                finished[name] = ("timeout", "brain silent: held a safe stop")
        # Contacts, and the ground truth when a primitive ended, come before the statuses:
        # an experimenter deciding at the end of a primitive has them all by then.
        for kind, robot, thing in self.referee.new_contacts():
            out.append(self._event(kind, robot, thing))
        if finished or self.sim_time_s >= self._next_referee_sim_s - _EPS_S:
            if self.sim_time_s >= self._next_referee_sim_s - _EPS_S:
                self._next_referee_sim_s += self.referee_period_s
            if not self._unread(keys.referee_state(self.world_name)):
                out.append(self.referee_state())
        if (
            self.overview
            and self._next_overview_sim_s - _EPS_S <= self.sim_time_s <= self.overview_until_s
        ):
            self._next_overview_sim_s += self.overview_period_s
            out += self._overview_frame(self.overview)
        for name, r in self.robots.items():
            slot = self.lockstep.slots[name]
            if name in finished:
                state, reason = finished[name]
                out += self._frame(r, last=True) + self._proprio(r)
                out.append(self._status(name, slot.command_seq, slot.primitive, state, reason))
                self.lockstep.finish(name)
                continue
            if self.sim_time_s >= r.next_frame_sim_s - _EPS_S:
                r.next_frame_sim_s += r.spec.camera.period_s
                out += self._frame(r, last=False)
            if self.sim_time_s >= r.next_proprio_sim_s - _EPS_S:
                r.next_proprio_sim_s += r.spec.proprio_period_s
                out += self._proprio(r)
        clock = keys.clock(self.world_name)
        if not self._unread(clock):
            out.append(
                self._msg(
                    clock,
                    SimClock,
                    step=self.physics_steps,
                    running_robots=self.lockstep.robots_in(Phase.RUNNING)
                    + self.lockstep.robots_in(Phase.HOLDING),
                    waiting_robots=self.lockstep.robots_in(Phase.WAITING),
                )
            )
        return out


def _always(_key: str) -> bool:
    return True


def robot_placements(world: WorldSpec, robots: list[str], in_order: bool = False) -> WorldSpec:
    """The world with its robots replaced by ``robots`` (``name=spec`` or a spec name/path).

    A robot named in the world keeps its placement (unless ``in_order``); the others take the
    world's unclaimed placements in order, then line up along y at x = 0.
    """
    if not robots:
        return world
    entries = [_entry(robot) for robot in robots]
    known = {} if in_order else {p.name: p for p in world.robots}
    claimed = {name for name, _ in entries if name in known}
    free = [p for p in world.robots if p.name not in claimed]
    placed = []
    for i, (name, spec) in enumerate(entries):
        if name in known:
            placed.append(known[name].model_copy(update={"spec": spec}))
        elif free:
            placed.append(free.pop(0).model_copy(update={"name": name, "spec": spec}))
        else:
            placed.append(PlacementSpec(name=name, spec=spec, xy_m=(0.0, 0.6 * i)))
    return world.model_copy(update={"robots": tuple(placed)})


def _entry(robot: str) -> tuple[str, str]:
    """A robot's name and spec from ``name=spec``, or from a spec name/path alone (also as
    ``spec=``), named as its file."""
    name, _, spec = robot.partition("=")
    return (name, spec) if spec else (spec_mod.resolve(name).stem, name)
