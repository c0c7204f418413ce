"""The zenoh router at the head of the compose graph (zenohd is not needed): on loopback by
default, or as a router's config file says (``VM_ZENOH_ROUTER_CONFIG``)."""

from __future__ import annotations

import signal
import threading

import zenoh

from services.runtime import zenoh_config

DENIALS_LOG = "zenoh::net::routing::interceptor::access_control=trace,warn"
"""Zenoh's log filter that shows every access-control decision (``... is unauthorized to Put
(ingress) on <key>``, with the client's certificate name), once per key and client."""


def serve(config: zenoh.Config | None = None, log_denials: bool = False) -> None:
    """Run a router session until SIGINT/SIGTERM (``log_denials``: secure mode's refusals go
    to stderr)."""
    if log_denials:
        zenoh.init_log_from_env_or(DENIALS_LOG)
    stop = threading.Event()
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda *_: stop.set())
    chosen = config or zenoh_config.load_router()
    with zenoh.open(chosen):
        where = ", ".join(zenoh_config.listen_endpoints(chosen))
        print(f"zenoh router listening on {where}", flush=True)
        while not stop.wait(0.2):  # a timed wait: the signal may land in a zenoh thread
            pass


if __name__ == "__main__":
    serve()
