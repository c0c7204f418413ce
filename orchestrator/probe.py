"""The compose file's readiness probes, quick to start: ``python -m orchestrator.probe``.

A probe runs every second for every starting service, so it imports only zenoh and the key
names (about 0.6 s), not the CLI with torch and pybullet (5–8 s, more than a probe's timeout
on a loaded machine)::

    python -m orchestrator.probe router
    python -m orchestrator.probe alive qlearner mobile --world sketch
"""

from __future__ import annotations

import argparse
import os
from pathlib import Path

from schemas import keys
from services.runtime import router, zenoh_config
from services.runtime.zenoh_bus import ZenohBus


def alive(service: str, robot: str, world: str, config: Path | None = None) -> bool:
    """True when SERVICE for ROBOT holds its liveliness token (``config``, else
    ``$VM_ZENOH_CONFIG``, else the loopback router with a 1 s connect timeout)."""
    configured = config or os.environ.get(zenoh_config.CONFIG_ENV)
    bus = ZenohBus(
        zenoh_config.load(configured) if configured else zenoh_config.client_config(1000)
    )
    try:
        return bool(bus.alive(keys.alive(world, service, robot), timeout_s=1.0))
    finally:
        bus.close()


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m orchestrator.probe", description=__doc__)
    probes = parser.add_subparsers(dest="probe", required=True)
    probes.add_parser("router", help="the loopback router accepts a client")
    found = probes.add_parser("alive", help="a service holds its liveliness token")
    found.add_argument("service")
    found.add_argument("robot")
    found.add_argument("--world", default="default")
    args = parser.parse_args(argv)
    if args.probe == "router":
        return 0 if router.reachable() else 1
    return 0 if alive(args.service, args.robot, args.world) else 1


if __name__ == "__main__":
    raise SystemExit(main())
