"""A scenario's compose processes on a private zenoh router, with the experimenter's node.

The launcher runs the named processes of the compose file (in a thread of this process, each
service its own process) on a router at a free loopback port, so a run never meets another
run's bus; the run's settings reach the services through the compose file's ``${VM_…}``
variables. The graph is ready once every service's liveliness token is seen: a service declares
it after its subscriptions, so no frame or task of the run can come before a service listens.
"""

from __future__ import annotations

import os
import signal
import socket
import threading
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path

from orchestrator import compose
from orchestrator.launcher import Launcher
from schemas import keys
from services.runtime import Node
from services.runtime.zenoh_bus import client_bus

READY_S = 180.0
"""Wall seconds for every service to come up (torch imports take long on a loaded machine)."""


def _interrupt(*_: object) -> None:
    raise KeyboardInterrupt


def free_port() -> int:
    """A loopback TCP port nobody listens on now."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


@contextmanager
def zenoh_graph(
    compose_file: Path,
    run_dir: Path,
    world: str,
    robot: str,
    processes: dict[str, str],
    env: dict[str, str],
) -> Iterator[Node]:
    """The compose file's ``processes`` (service, or ``service/robot`` for another robot's,
    → process) with ``env`` on a private router; yields the experimenter's node once each
    service is alive for ``robot`` (the sim for all robots). The services' output goes to
    ``run_dir/services.log``."""
    run_dir.mkdir(parents=True, exist_ok=True)
    os.environ.update(VM_ZENOH_ENDPOINT=f"tcp/127.0.0.1:{free_port()}", **env)
    log = (run_dir / "services.log").open("w")
    lock = threading.Lock()

    def write(line: str) -> None:
        with lock:
            log.write(line + "\n")
            log.flush()

    launcher = Launcher(compose.load(compose_file), only=list(processes.values()), out=write)
    thread = threading.Thread(target=launcher.run, daemon=True)
    signal.signal(signal.SIGTERM, _interrupt)  # unwind through the finally below: no orphans
    thread.start()
    try:
        with attached(world, robot, list(processes), None, READY_S, thread.is_alive) as node:
            yield node
    except TimeoutError as exc:
        raise RuntimeError(f"{exc} (see {run_dir}/services.log)") from None
    finally:
        launcher.stop()
        thread.join(timeout=30.0)
        launcher.shutdown()  # whatever a stuck thread left: every process group is stopped
        log.close()


@contextmanager
def attached(
    world: str,
    robot: str,
    services: list[str],
    config: Path | None = None,
    ready_s: float = READY_S,
    running: Callable[[], bool] = lambda: True,
) -> Iterator[Node]:
    """The experimenter's node on a running graph (``config``, else ``$VM_ZENOH_CONFIG``, else
    the loopback router), once each of ``services`` is alive for ``robot`` (the sim for all;
    ``service/other`` for another robot's)."""
    bus = client_bus(config)
    node = Node(bus, "orchestrator", robot, world)
    try:
        end = time.monotonic() + ready_s
        for name in services:
            service, _, other = name.partition("/")
            served = "all" if service == "sim" else other or robot
            while not node.bus.alive(keys.alive(world, service, served), timeout_s=1.0):
                if time.monotonic() > end or not running():
                    raise TimeoutError(f"{service} for {served} in world {world} is not up")
        node.ready()
        yield node
    finally:
        node.close()
