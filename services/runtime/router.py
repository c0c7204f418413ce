"""The zenoh router at the head of the compose graph (zenohd is not needed): on loopback by
default, or as a router's config file says (``VM_ZENOH_ROUTER_CONFIG``)."""

from __future__ import annotations

import signal
import threading

import zenoh

from services.runtime import zenoh_config


def serve(config: zenoh.Config | None = None) -> None:
    """Run a router session until SIGINT/SIGTERM."""
    stop = threading.Event()
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda *_: stop.set())
    chosen = config or zenoh_config.load_router()
    with zenoh.open(chosen):
        where = ", ".join(zenoh_config.listen_endpoints(chosen))
        print(f"zenoh router listening on {where}", flush=True)
        stop.wait()


def reachable(timeout_ms: int = 1000) -> bool:
    """True when a client session can reach the router (the compose readiness probe)."""
    try:
        zenoh.open(zenoh_config.client_config(connect_timeout_ms=timeout_ms)).close()
    except zenoh.ZError:
        return False
    return True


if __name__ == "__main__":
    serve()
