"""Sim throughput in lockstep over zenoh, cameras at 10 Hz.

``sketch``: the mobile robot taking random actions. ``pass``: both humanoids walking random
primitives at once (random parameters in range; a stand-in brain that drifts more than 0.3 m
from its start walks back, steering by the referee's ground truth, which no real brain reads).
Zenoh peer sessions on loopback (no router): the sim service in a thread, and stand-in brains
that answer every ``done`` with the next command. ``--secure`` runs the sketch twice, the sim
and the brain as clients of a plain router and then of a secure one (mutual TLS, access
control; identities ``sim`` and ``qlearner-mobile``), and prints ``secure_over_plain`` (the ratio
of sim seconds per wall second). Prints one JSON object last::

    .venv/bin/python benchmarks/sim_speed.py --scenario sketch --actions 300
    .venv/bin/python benchmarks/sim_speed.py --scenario pass --actions 200
    .venv/bin/python benchmarks/sim_speed.py --secure --actions 300
"""

from __future__ import annotations

import argparse
import json
import socket
import threading
import time
from collections.abc import Callable

import numpy as np
import zenoh

from schemas import keys
from schemas.commands import PrimitiveCommand, PrimitiveStatus, RobotDescription
from schemas.sensors import CameraImage
from services.runtime import Node, ZenohBus
from services.runtime.zenoh_config import peer_config
from sim.core import SimCore
from sim.service import SimService, SimSettings, build_core

HOME_RADIUS_M = 0.3


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def run(
    scenario: str,
    actions: int,
    seed: int,
    configs: tuple[zenoh.Config, zenoh.Config] | None = None,
) -> dict[str, object]:
    """Drive ``actions`` random actions through the bus and measure (``configs``: the sim's
    and the brain's zenoh configs; default two peers)."""
    settings = SimSettings(world="bench", layout=scenario, seed=seed)
    core = build_core(settings)
    robot = next(name for name, r in core.robots.items() if r.spec.kind == "mobile")
    if configs is None:
        endpoint = f"tcp/127.0.0.1:{_free_port()}"
        configs = (peer_config([endpoint], []), peer_config([], [endpoint]))
    sim_node = Node(ZenohBus(configs[0]), "sim", "all", settings.world)
    brain = Node(ZenohBus(configs[1]), "qlearner", robot, settings.world)
    service = SimService(sim_node, core)
    thread = threading.Thread(target=service.run, daemon=True)
    try:
        description = brain.wait_for(keys.description(settings.world, robot), RobotDescription)
        names = [p.name for p in description.primitives]
        rng = np.random.default_rng(seed)
        cmd = brain.publisher(keys.cmd(settings.world, robot), PrimitiveCommand)
        frames = [0]
        done = threading.Event()
        sent = [0]

        def send() -> None:
            sent[0] += 1
            name = names[int(rng.integers(len(names)))]
            cmd.put(PrimitiveCommand(seq=sent[0], robot=robot, primitive=name))

        def on_status(status: PrimitiveStatus) -> None:
            if status.state in ("done", "timeout", "fallen", "refused"):
                if sent[0] >= actions:
                    done.set()
                else:
                    send()

        brain.subscribe(keys.primitive_status(settings.world, robot), PrimitiveStatus, on_status)
        brain.subscribe(
            keys.camera(settings.world, robot),
            CameraImage,
            lambda _image: frames.__setitem__(0, frames[0] + 1),
        )
        time.sleep(0.5)  # let the subscriptions meet
        thread.start()
        wall_start = time.perf_counter()
        sim_start, steps_start = core.sim_time_s, core.physics_steps
        send()
        while not done.is_set():
            brain.spin_once(timeout_s=0.5)
        wall_s = time.perf_counter() - wall_start
        sim_s = core.sim_time_s - sim_start
        render_ms = np.array(core.render_s) * 1000.0
        return {
            "scenario": scenario,
            "sim_s_per_wall_s": round(sim_s / wall_s, 2),
            "render_ms": {
                "mean": round(float(render_ms.mean()), 2),
                "p50": round(float(np.percentile(render_ms, 50)), 2),
                "p95": round(float(np.percentile(render_ms, 95)), 2),
                "count": int(render_ms.size),
            },
            "physics_steps_per_s": round((core.physics_steps - steps_start) / wall_s),
            "actions": sent[0],
            "frames_received": frames[0],
            "sim_s": round(sim_s, 3),
            "wall_s": round(wall_s, 3),
        }
    finally:
        sim_node.stop()
        thread.join(timeout=5.0)
        brain.close()
        sim_node.close()
        core.close()


class _Walker:
    """A stand-in humanoid brain: random approach primitives, back home when it strays."""

    def __init__(self, core: SimCore, brain: Node, world: str, robot: str, seed: int) -> None:
        self.core, self.robot = core, robot
        self.body = core.robots[robot].body
        self.home_xy_m = self.body.base_pose()[0][:2].copy()
        description = brain.wait_for(keys.description(world, robot), RobotDescription)
        self.approach = [p for p in description.primitives if p.module == "approach"]
        self.rng = np.random.default_rng(seed)
        self.cmd = brain.publisher(keys.cmd(world, robot), PrimitiveCommand)
        self.sent = 0
        self.falls = 0

    def send(self) -> None:
        """The next command: ``stand`` first, then random steps that stay near home."""
        self.sent += 1
        if self.sent == 1:
            self.cmd.put(PrimitiveCommand(seq=self.sent, robot=self.robot, primitive="stand"))
            return
        position, _ = self.body.base_pose()
        away = self.home_xy_m - position[:2]
        bearing = float(np.angle(complex(*away))) - self.body.yaw_rad()
        bearing = float(np.angle(np.exp(1j * bearing)))
        params: tuple[float, ...]
        if np.hypot(*away) > HOME_RADIUS_M and abs(bearing) > 0.3:
            name, params = f"curve_walk_{'left' if bearing > 0 else 'right'}", (0.2, 1.0)
        elif np.hypot(*away) > HOME_RADIUS_M:
            name, params = "forward_walk_left", (1.0, 0.0)
        else:
            primitive = self.approach[int(self.rng.integers(len(self.approach)))]
            name = primitive.name
            params = tuple(float(self.rng.uniform(p.min, p.max)) for p in primitive.params)
        spec = next(p for p in self.approach if p.name == name)
        values = {p.name: float(v) for p, v in zip(spec.params, params, strict=True)}
        self.cmd.put(
            PrimitiveCommand(seq=self.sent, robot=self.robot, primitive=name, params=values)
        )


def run_pass(actions: int, seed: int) -> dict[str, object]:
    """Both humanoids walk ``actions`` random primitives each, in lockstep through the bus."""
    settings = SimSettings(world="bench", layout="pass", seed=seed)
    core = build_core(settings)
    robots = [name for name, r in core.robots.items() if r.spec.kind == "humanoid"]
    render_s: dict[str, list[float]] = {name: [] for name in robots}
    for name in robots:
        body = core.robots[name].body
        body.camera_image = _timed(body.camera_image, render_s[name])  # type: ignore[method-assign]
    endpoint = f"tcp/127.0.0.1:{_free_port()}"
    sim_node = Node(ZenohBus(peer_config([endpoint], [])), "sim", "all", settings.world)
    brains = {
        r: Node(ZenohBus(peer_config([], [endpoint])), "behavior", r, settings.world)
        for r in robots
    }
    service = SimService(sim_node, core)
    thread = threading.Thread(target=service.run, daemon=True)
    finished: set[str] = set()
    lock = threading.Lock()
    all_finished = threading.Event()
    # Each brain answers in its own thread, as separate brain processes would.
    brain_threads = [threading.Thread(target=b.spin, daemon=True) for b in brains.values()]
    try:
        walkers = {
            r: _Walker(core, brains[r], settings.world, r, seed + i) for i, r in enumerate(robots)
        }

        def on_status(status: PrimitiveStatus) -> None:
            walker = walkers[status.robot]
            if status.state == "fallen":
                walker.falls += 1
            if status.state in ("done", "timeout", "fallen", "refused"):
                with lock:
                    if walker.sent > actions:
                        finished.add(status.robot)
                    if len(finished) == len(walkers):
                        all_finished.set()
                        return
                # Keep every robot busy until all are done: the lockstep waits for an idle one.
                walker.send()

        for r, brain in brains.items():
            brain.subscribe(keys.primitive_status(settings.world, r), PrimitiveStatus, on_status)
        time.sleep(0.5)  # let the subscriptions meet
        thread.start()
        wall_start, cpu_start = time.perf_counter(), time.process_time()
        sim_start, steps_start = core.sim_time_s, core.physics_steps
        for brain_thread in brain_threads:
            brain_thread.start()
        for walker in walkers.values():
            walker.send()
        all_finished.wait()
        wall_s = time.perf_counter() - wall_start
        cpu_s = time.process_time() - cpu_start
        sim_s = core.sim_time_s - sim_start
        return {
            "scenario": "pass",
            "sim_s_per_wall_s": round(sim_s / wall_s, 2),
            "sim_s_per_cpu_s": round(sim_s / cpu_s, 2),
            "render_ms": {r: round(1000.0 * float(np.mean(render_s[r])), 2) for r in robots},
            "physics_steps_per_s": round((core.physics_steps - steps_start) / wall_s),
            "falls": sum(w.falls for w in walkers.values()),
            "primitives": sum(w.sent - 1 for w in walkers.values()),  # stand excluded
            "frames": {r: len(render_s[r]) for r in robots},
            "sim_s": round(sim_s, 3),
            "wall_s": round(wall_s, 3),
        }
    finally:
        sim_node.stop()
        thread.join(timeout=5.0)
        for brain in brains.values():
            brain.stop()
        for brain_thread in brain_threads:
            if brain_thread.is_alive():
                brain_thread.join(timeout=1.0)
        for brain in brains.values():
            brain.close()
        sim_node.close()
        core.close()


def _timed(render: Callable[[], np.ndarray], into: list[float]) -> Callable[[], np.ndarray]:
    def timed() -> np.ndarray:
        started = time.perf_counter()
        image = render()
        into.append(time.perf_counter() - started)
        return image

    return timed


def _number(value: object) -> float:
    assert isinstance(value, int | float)
    return float(value)


def secure(actions: int, seed: int) -> dict[str, object]:
    """The sketch through a plain router, then through a secure one."""
    from orchestrator.secure import side_by_side

    with side_by_side(("mobile",), _free_port(), _free_port()) as routers:
        found = {
            leg: run(
                "sketch",
                actions,
                seed,
                (routers.config(leg, "sim"), routers.config(leg, "qlearner-mobile")),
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
    parser.add_argument("--actions", type=int, default=300)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--secure", action="store_true", help="secure router against plain")
    args = parser.parse_args()
    if args.secure:
        print(json.dumps(secure(args.actions, args.seed)))
    elif args.scenario == "pass":
        print(json.dumps(run_pass(args.actions, args.seed)))
    else:
        print(json.dumps(run(args.scenario, args.actions, args.seed)))


if __name__ == "__main__":
    main()
