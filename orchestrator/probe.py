"""The compose file's readiness probes, quick to start: ``python -m orchestrator.probe``.

A probe runs every second for every starting service, so it imports only zenoh and the key
names (about 0.6 s), not the CLI with torch and pybullet (5–8 s, more than a probe's timeout
on a loaded machine)::

    python -m orchestrator.probe router    # a probe put through it arrives
    python -m orchestrator.probe alive qlearner mobile --world sketch
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

import zenoh

from schemas import keys
from services.runtime import zenoh_config
from services.runtime.zenoh_bus import ZenohBus


def router_delivers(timeout_ms: int = 1000, timeout_s: float = 2.0) -> str | None:
    """None when a probe one client puts through the loopback router arrives at another (the
    router accepts clients and routes between them); else why not, in one line."""
    from orchestrator import doctor

    sessions: dict[str, zenoh.Session] = {}
    try:
        for name in ("put", "get"):
            sessions[name] = zenoh.open(zenoh_config.client_config(connect_timeout_ms=timeout_ms))
        checks = doctor.delivery(sessions, [("put", "get")], timeout_s)
    except zenoh.ZError:
        return f"no router answers at {zenoh_config.endpoint()} within {timeout_ms} ms"
    finally:
        doctor.close(sessions)
    return None if all(c.ok for c in checks) else doctor.summary(checks)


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
    probes.add_parser("router", help="the loopback router delivers between two clients")
    found = probes.add_parser("alive", help="a service holds its liveliness token")
    found.add_argument("service")
    found.add_argument("robot")
    found.add_argument("--world", default="default")
    args = parser.parse_args(argv)
    if args.probe == "router":
        why = router_delivers()
        if why is not None:
            print(f"router: {why}", file=sys.stderr)
        return 0 if why is None else 1
    return 0 if alive(args.service, args.robot, args.world) else 1


if __name__ == "__main__":
    raise SystemExit(main())
