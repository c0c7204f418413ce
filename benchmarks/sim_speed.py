"""Sim throughput in lockstep over zenoh, cameras at 10 Hz, against the same world stepped bare.

``sketch``: the mobile robot taking random actions. ``pass``: both humanoids walking random
primitives at once (random parameters in range; a stand-in brain that drifts more than 0.3 m
from its start walks back, steering by the referee's ground truth, which no real brain reads).
Zenoh peer sessions on loopback (no router): the sim service in a thread, and one stand-in brain
per robot in its own thread that reads its camera frames, as a real one does, and answers every
``done`` with the next command.

``--bare`` first steps the same world (bodies, physics settings, firmware, the camera renders on
the same schedule) in this thread with no bus, no lockstep and no messages, then runs the
service, and prints both and ``service_over_bare`` (the ratio of sim seconds per wall second).
``--profile`` times the parts of the sim's thread and prints milliseconds per sim second.
``--secure`` runs the sketch twice, the sim and the brain as clients of a plain router and then
of a secure one (mutual TLS, access control; identities ``sim`` and ``qlearner-mobile``), and
prints ``secure_over_plain``. Prints one JSON object last::

    .venv/bin/python benchmarks/sim_speed.py --scenario sketch --actions 300
    .venv/bin/python benchmarks/sim_speed.py --scenario pass --actions 200 --bare
    .venv/bin/python benchmarks/sim_speed.py --scenario pass --actions 100 --profile
    .venv/bin/python benchmarks/sim_speed.py --secure --actions 300
"""

from __future__ import annotations

import argparse
import json
import socket
import subprocess
import sys
import tempfile
import threading
import time
from collections import defaultdict
from collections.abc import Callable, Iterator
from contextlib import contextmanager, nullcontext
from functools import partial
from pathlib import Path
from typing import Any

import numpy as np
import pybullet as pb
import zenoh

from schemas import keys
from schemas.codec import encode
from schemas.commands import PrimitiveCommand, PrimitiveSpec, PrimitiveStatus, RobotDescription
from schemas.referee import RefereeState
from schemas.sensors import CameraImage
from services.runtime import Node, ZenohBus
from services.runtime import node as node_module
from services.runtime.zenoh_config import peer_config, peer_json
from sim import body as body_module
from sim.core import CONTROL_DT_S, PHYSICS_HZ, SimCore
from sim.service import SimService, SimSettings, build_core

HOME_RADIUS_M = 0.3
ENDED = ("done", "timeout", "fallen", "refused")

Command = tuple[str, dict[str, float]]


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


Pose = Callable[[], tuple[float, float, float]]
"""A robot's true x, y and yaw."""


class _Random:
    """A stand-in mobile brain: a random primitive each time, at its default parameters."""

    def __init__(self, primitives: list[PrimitiveSpec], rng: np.random.Generator) -> None:
        self.names = [p.name for p in primitives]
        self.rng = rng

    def next(self) -> Command:
        return self.names[int(self.rng.integers(len(self.names)))], {}


class _Walker:
    """A stand-in humanoid brain: ``stand``, then random approach primitives, back home when it
    strays (by its true pose, which only a benchmark may read)."""

    def __init__(self, primitives: list[PrimitiveSpec], rng: np.random.Generator, pose: Pose):
        self.approach = {p.name: p for p in primitives if p.module == "approach"}
        self.rng, self.pose = rng, pose
        self.started = False
        self.home_xy_m: np.ndarray | None = None

    def next(self) -> Command:
        if not self.started:
            self.started = True
            return "stand", {}
        x, y, yaw = self.pose()
        if self.home_xy_m is None:  # where it stood up
            self.home_xy_m = np.array([x, y])
        away = self.home_xy_m - (x, y)
        bearing = float(np.angle(np.exp(1j * (np.angle(complex(*away)) - yaw))))
        params: tuple[float, ...]
        if np.hypot(*away) > HOME_RADIUS_M and abs(bearing) > 0.3:
            name, params = f"curve_walk_{'left' if bearing > 0 else 'right'}", (0.2, 1.0)
        elif np.hypot(*away) > HOME_RADIUS_M:
            name, params = "forward_walk_left", (1.0, 0.0)
        else:
            names = list(self.approach)
            name = names[int(self.rng.integers(len(names)))]
            ranges = self.approach[name].params
            params = tuple(float(self.rng.uniform(p.min, p.max)) for p in ranges)
        spec = self.approach[name]
        return name, {p.name: float(v) for p, v in zip(spec.params, params, strict=True)}


class _Driver:
    """One robot's stand-in brain: the commands it sends and what it counted."""

    def __init__(self, description: RobotDescription, seed: int, pose: Pose) -> None:
        rng = np.random.default_rng(seed)
        humanoid = description.body_kind == "humanoid"
        primitives = description.primitives
        self.brain = _Walker(primitives, rng, pose) if humanoid else _Random(primitives, rng)
        self.sent = self.falls = self.frames = 0

    def next(self) -> Command:
        self.sent += 1
        return self.brain.next()


def _true_pose(core: SimCore, robot: str) -> Pose:
    body = core.robots[robot].body

    def pose() -> tuple[float, float, float]:
        x, y, _ = body.base_pose()[0]
        return float(x), float(y), body.yaw_rad()

    return pose


def _counted(drivers: dict[str, _Driver]) -> dict[str, dict[str, int]]:
    return {r: {"sent": d.sent, "falls": d.falls, "frames": d.frames} for r, d in drivers.items()}


def _figures(
    steps: int, counted: dict[str, dict[str, int]], wall_s: float, cpu_s: float, sim_s: float
) -> dict[str, object]:
    return {
        "sim_s_per_wall_s": round(sim_s / wall_s, 2),
        "sim_s_per_cpu_s": round(sim_s / cpu_s, 2),
        "physics_steps_per_s": round(steps / wall_s),
        "falls": sum(c["falls"] for c in counted.values()),
        "primitives": sum(c["sent"] for c in counted.values()),
        "frames": {r: c["frames"] for r, c in counted.items()},
        "sim_s": round(sim_s, 3),
        "wall_s": round(wall_s, 3),
    }


def bare(
    scenario: str, actions: int, seed: int, physics: dict[str, float] | None = None
) -> dict[str, object]:
    """The world stepped in this thread as the sim steps it, with no bus, lockstep or messages:
    each robot's firmware runs its stand-in's primitives back to back, each camera renders on
    its period and at the end of every primitive. ``physics``: pybullet engine parameters set
    over the sim's own (a variant to compare); with it, pybullet's own timings of the first sim
    second are read too (``step_ms``)."""
    core = build_core(SimSettings(world="bench", layout=scenario, seed=seed))
    if physics:
        pb.setPhysicsEngineParameter(physicsClientId=core.client, **physics)
    drivers = {
        robot: _Driver(core.description(robot), seed + i, _true_pose(core, robot))
        for i, robot in enumerate(core.robots)
    }
    next_frame_s: dict[str, float] = {}
    fallen: set[str] = set()

    def begin(robot: str) -> None:
        primitive, params = drivers[robot].next()
        core.robots[robot].firmware.start(primitive, params)
        next_frame_s[robot] = core.sim_time_s + core.robots[robot].spec.camera.period_s

    def frame(robot: str) -> None:
        core.robots[robot].body.camera_image()
        drivers[robot].frames += 1

    folder = tempfile.TemporaryDirectory(prefix="vm-timings-")
    timings = Path(folder.name) / "timings.json"
    try:
        for robot in core.robots:
            begin(robot)
        wall_start, cpu_start = time.perf_counter(), time.process_time()
        log = None
        if physics is not None:
            log = pb.startStateLogging(
                pb.STATE_LOGGING_PROFILE_TIMINGS, str(timings), physicsClientId=core.client
            )
        while any(d.sent <= actions for d in drivers.values()):
            if log is not None and core.physics_steps == PHYSICS_HZ:  # the first sim second
                pb.stopStateLogging(log, physicsClientId=core.client)
            ended = {name for name, r in core.robots.items() if r.firmware.tick(CONTROL_DT_S)}
            core.advance_physics()
            for name, r in core.robots.items():
                if name not in ended and name not in fallen and r.firmware.fallen():
                    fallen.add(name)
                    drivers[name].falls += 1
                    r.firmware.stop()
                    ended.add(name)
                if name in ended:
                    frame(name)
                    begin(name)
                elif core.sim_time_s >= next_frame_s[name] - 1e-9:
                    next_frame_s[name] += r.spec.camera.period_s
                    frame(name)
        wall_s = time.perf_counter() - wall_start
        cpu_s = time.process_time() - cpu_start
        found = _figures(core.physics_steps, _counted(drivers), wall_s, cpu_s, core.sim_time_s)
        found["ended_at"] = {name: _rounded(_true_pose(core, name)()) for name in core.robots}
        if log is not None:
            found["step_ms"] = _step_parts(Path(f"{timings}_0.json"))
        return found
    finally:
        core.close()
        folder.cleanup()


def _rounded(values: tuple[float, ...]) -> list[float]:
    return [round(v, 3) for v in values]


#: pybullet's timing scopes of a step, by what they do.
_STEP_PARTS = {
    "step": "internalSingleStepSimulation",
    "solver setup": "solveGroupCacheFriendlySetup",
    "solver iterations": "solveGroupCacheFriendlyIterations",
    "collision detection": "performDiscreteCollisionDetection",
}


def _step_parts(path: Path) -> dict[str, float]:
    """Milliseconds per physics step of the parts in a pybullet profile-timings file."""
    events = json.loads(path.read_text())["traceEvents"]
    spent: defaultdict[str, float] = defaultdict(float)
    opened: dict[str, float] = {}
    for event in events:
        name = event["name"].rstrip("0123456789")
        if event["ph"] == "B":
            opened[name] = float(event["ts"])
        elif name in opened:
            spent[name] += float(event["ts"]) - opened.pop(name)
    steps = max(
        1, sum(e["ph"] == "B" and e["name"].startswith(_STEP_PARTS["step"]) for e in events)
    )
    return {part: round(spent[scope] / steps / 1000.0, 3) for part, scope in _STEP_PARTS.items()}


class _Profile:
    """Wall time of the parts of the sim's thread, by wrapping what it calls."""

    def __init__(self) -> None:
        self.spent: defaultdict[str, float] = defaultdict(float)
        self.thread: int | None = None

    def wrap(self, owner: Any, name: str, label: str) -> Callable[[], None]:
        """Time ``owner.name`` under ``label`` (in the sim's thread only); returns the undo."""
        original = getattr(owner, name)

        def timed(*args: Any, **kwargs: Any) -> Any:
            if threading.get_ident() != self.thread:
                return original(*args, **kwargs)
            started = time.perf_counter()
            try:
                return original(*args, **kwargs)
            finally:
                self.spent[label] += time.perf_counter() - started

        setattr(owner, name, timed)
        return lambda: setattr(owner, name, original)

    @contextmanager
    def on(self) -> Iterator[None]:
        """Wrap the parts for as long as the block runs."""
        undo = [
            self.wrap(pb, "stepSimulation", "physics"),
            self.wrap(body_module.Camera, "render", "render"),
            self.wrap(SimCore, "step", "core step"),
            self.wrap(SimService, "publish", "publish"),
            self.wrap(node_module, "encode", "encode"),
            self.wrap(ZenohBus, "put", "zenoh put"),
            self.wrap(node_module.Node, "drain", "commands"),
            self.wrap(node_module.Node, "spin_once", "waiting"),
        ]
        try:
            yield
        finally:
            for restore in undo:
                restore()

    def per_sim_s(self, sim_s: float, wall_s: float) -> dict[str, float]:
        """Milliseconds per sim second of each part, the core's remainder named apart."""
        ms = {k: 1000.0 * v / sim_s for k, v in self.spent.items()}
        ms["core other (firmware, sensors, messages)"] = ms.get("core step", 0.0) - sum(
            ms.get(k, 0.0) for k in ("physics", "render")
        )
        ms["wall"] = 1000.0 * wall_s / sim_s
        return {k: round(v, 1) for k, v in sorted(ms.items(), key=lambda kv: -kv[1])}


def stand_ins(config: str, world: str, services: dict[str, str], actions: int, seed: int) -> None:
    """The brains' process: one node per robot (``services``: robot to service name), each in
    its own thread; prints what they counted as JSON once every robot has run ``actions``."""
    nodes = {
        robot: Node(ZenohBus(zenoh.Config.from_json5(config)), name, robot, world)
        for robot, name in services.items()
    }
    poses: dict[str, tuple[float, float, float]] = {}

    def on_state(state: RefereeState) -> None:
        poses.update({b.name: (b.x_m, b.y_m, b.yaw_rad) for b in state.bodies})

    drivers = {
        robot: _Driver(node.robot_description(), seed + i, partial(poses.__getitem__, robot))
        for i, (robot, node) in enumerate(nodes.items())
    }
    lock = threading.Lock()
    finished = threading.Event()

    def send(robot: str) -> None:
        primitive, params = drivers[robot].next()
        cmd = PrimitiveCommand(
            seq=drivers[robot].sent, robot=robot, primitive=primitive, params=params
        )
        nodes[robot].bus.put(keys.cmd(world, robot), encode(cmd))

    def on_status(status: PrimitiveStatus) -> None:
        driver = drivers[status.robot]
        driver.falls += status.state == "fallen"
        if status.state not in ENDED:
            return
        with lock:
            if all(d.sent > actions for d in drivers.values()):
                finished.set()
            else:  # the lockstep waits for an idle robot: keep each busy until all are done
                send(status.robot)

    def counter(robot: str) -> Callable[[CameraImage], None]:
        def count(_image: CameraImage) -> None:
            drivers[robot].frames += 1

        return count

    first = next(iter(nodes.values()))
    if "behavior" in services.values():
        first.subscribe(keys.referee_state(world), RefereeState, on_state)
    for robot, node in nodes.items():
        node.subscribe(keys.primitive_status(world, robot), PrimitiveStatus, on_status)
        node.subscribe(keys.camera(world, robot), CameraImage, counter(robot))
    threads = [threading.Thread(target=n.spin, daemon=True) for n in nodes.values()]
    for thread in threads:
        thread.start()
    time.sleep(0.5)  # let the subscriptions meet
    for robot in nodes:
        send(robot)
    finished.wait()
    print(json.dumps(_counted(drivers)), flush=True)
    for node in nodes.values():
        node.close()


def service(
    scenario: str,
    actions: int,
    seed: int,
    configs: tuple[zenoh.Config, str] | None = None,
    profile: _Profile | None = None,
) -> dict[str, object]:
    """The sim service in this thread, in lockstep with stand-in brains in another process
    (``configs``: the sim's zenoh config and the brains' as JSON; default peers)."""
    settings = SimSettings(world="bench", layout=scenario, seed=seed)
    core = build_core(settings)
    if configs is None:
        endpoint = f"tcp/127.0.0.1:{_free_port()}"
        configs = (peer_config([endpoint], []), json.dumps(peer_json([], [endpoint])))
    sim_node = Node(ZenohBus(configs[0]), "sim", "all", settings.world)
    sim = SimService(sim_node, core)
    # the brain services whose liveliness the lockstep waits for, by kind of body
    services = {
        r: "behavior" if x.spec.kind == "humanoid" else "qlearner" for r, x in core.robots.items()
    }
    brains = subprocess.Popen(
        [
            sys.executable,
            __file__,
            "--stand-ins",
            configs[1],
            "--world",
            settings.world,
            "--services",
            json.dumps(services),
            "--actions",
            str(actions),
            "--seed",
            str(seed),
        ],
        stdout=subprocess.PIPE,
        cwd=Path(__file__).resolve().parents[1],
    )
    started: tuple[float, float, float, int] | None = None
    ended = started
    try:
        if profile is not None:
            profile.thread = threading.get_ident()
        with profile.on() if profile else nullcontext():
            sim_node.ready()
            while brains.poll() is None:
                if sim.run_once():
                    now = time.perf_counter(), time.process_time(), core.sim_time_s
                    ended = (*now, core.physics_steps)
                    started = started or ended
        stdout, _ = brains.communicate()
    finally:
        brains.kill()
        sim_node.close()
        core.close()
    if brains.returncode != 0 or started is None or ended is None:
        raise RuntimeError(f"the stand-in brains failed (exit {brains.returncode})")
    counted = json.loads(stdout.decode().strip().splitlines()[-1])
    wall_s, cpu_s, sim_s = (e - s for e, s in zip(ended[:3], started[:3], strict=True))
    found = _figures(ended[3] - started[3], counted, wall_s, cpu_s, sim_s)
    render_ms = np.array(core.render_s) * 1000.0
    found["render_ms"] = {
        "mean": round(float(render_ms.mean()), 2),
        "p95": round(float(np.percentile(render_ms, 95)), 2),
        "count": int(render_ms.size),
    }
    if profile is not None:
        found["ms_per_sim_s"] = profile.per_sim_s(sim_s, wall_s)
    return found


def _number(value: object) -> float:
    assert isinstance(value, int | float)
    return float(value)


def side_by_side(scenario: str, actions: int, seed: int) -> dict[str, object]:
    """Bare, then through the service, and the ratio."""
    alone = bare(scenario, actions, seed)
    served = service(scenario, actions, seed)
    ratio = _number(served["sim_s_per_wall_s"]) / _number(alone["sim_s_per_wall_s"])
    return {
        "scenario": scenario,
        "bare": alone,
        "service": served,
        "service_over_bare": round(ratio, 3),
    }


def secure(actions: int, seed: int) -> dict[str, object]:
    """The sketch through a plain router, then through a secure one."""
    from orchestrator.secure import side_by_side as routers_side_by_side

    with routers_side_by_side(("mobile",), _free_port(), _free_port()) as routers:
        found = {
            leg: service(
                "sketch",
                actions,
                seed,
                (routers.config(leg, "sim"), json.dumps(routers.client(leg, "qlearner-mobile"))),
            )
            for leg in ("plain", "secure")
        }
    speed = {leg: _number(r["sim_s_per_wall_s"]) for leg, r in found.items()}
    return {
        "sim_s_per_wall_s": speed,
        "secure_over_plain": round(speed["secure"] / speed["plain"], 3),
        "actions": actions,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--scenario", default="sketch", help="world layout in sim/worlds/")
    parser.add_argument("--actions", type=int, default=300, help="primitives per robot")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--bare", action="store_true", help="bare stepping, then the service")
    parser.add_argument(
        "--physics", metavar="JSON", help="only the bare stepping, with these pybullet parameters"
    )
    parser.add_argument("--profile", action="store_true", help="time the sim thread's parts")
    parser.add_argument("--secure", action="store_true", help="secure router against plain")
    parser.add_argument("--stand-ins", metavar="CONFIG", help=argparse.SUPPRESS)
    parser.add_argument("--world", help=argparse.SUPPRESS)
    parser.add_argument("--services", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.stand_ins:
        stand_ins(args.stand_ins, args.world, json.loads(args.services), args.actions, args.seed)
        return
    if args.secure:
        found = secure(args.actions, args.seed)
    elif args.physics is not None:
        found = {"physics": json.loads(args.physics)} | bare(
            args.scenario, args.actions, args.seed, json.loads(args.physics)
        )
    elif args.bare:
        found = side_by_side(args.scenario, args.actions, args.seed)
    else:
        profile = _Profile() if args.profile else None
        found = {"scenario": args.scenario} | service(
            args.scenario, args.actions, args.seed, profile=profile
        )
    print(json.dumps(found))


if __name__ == "__main__":
    main()
