"""Sim throughput: the mobile robot taking random actions, camera at 10 Hz, in lockstep over zenoh.

Two zenoh peer sessions on loopback (no router): the sim service in a thread, and a stand-in
brain that answers every ``done`` with a random action. Prints one JSON object last::

    .venv/bin/python benchmarks/sim.py --scenario sketch --actions 300
"""

from __future__ import annotations

import argparse
import json
import socket
import sys
import threading
import time
from pathlib import Path

# This script is called sim.py like the package it measures: keep its own folder off the path.
_HERE = Path(__file__).resolve().parent
sys.path[:] = [p for p in sys.path if Path(p or ".").resolve() != _HERE]

import numpy as np  # noqa: E402

from schemas import keys  # noqa: E402
from schemas.commands import PrimitiveCommand, PrimitiveStatus, RobotDescription  # noqa: E402
from schemas.sensors import CameraImage  # noqa: E402
from services.runtime import Node, ZenohBus  # noqa: E402
from services.runtime.zenoh_config import peer_config  # noqa: E402
from sim.service import SimService, SimSettings, build_core  # noqa: E402


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def run(scenario: str, actions: int, seed: int) -> dict[str, object]:
    """Drive ``actions`` random actions through the bus and measure."""
    settings = SimSettings(world="bench", layout=scenario, seed=seed)
    core = build_core(settings)
    robot = next(name for name, r in core.robots.items() if r.spec.kind == "mobile")
    endpoint = f"tcp/127.0.0.1:{_free_port()}"
    sim_node = Node(ZenohBus(peer_config([endpoint], [])), "sim", "all", settings.world)
    brain = Node(ZenohBus(peer_config([], [endpoint])), "qlearner", robot, settings.world)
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


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--scenario", default="sketch", help="world layout in sim/worlds/")
    parser.add_argument("--actions", type=int, default=300)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    print(json.dumps(run(args.scenario, args.actions, args.seed)))


if __name__ == "__main__":
    main()
