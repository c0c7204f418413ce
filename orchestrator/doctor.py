"""`visuomotor doctor`: does the split graph really deliver? From any host it checks that every
host's router is reachable, that a probe put on each host's router arrives on every other
host's (and how long it took), that the sim's clock advances, and that every expected service
holds its liveliness token. A dataflow that starts and delivers nothing fails here, loudly.

The same delivery check gates ``visuomotor up --host``: the host's router is healthy only once
its probes arrive on the other hosts' routers and theirs on it, so no service starts on a bus
that does not deliver.
"""

from __future__ import annotations

import itertools
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass

import zenoh

from orchestrator.hosts import Hosts
from schemas import keys
from schemas.codec import decode, encode
from schemas.commands import SimClock
from schemas.health import DeliveryProbe
from services.runtime import zenoh_config

CONNECT_MS = 2000
WORLD = "doctor"
"""The world chunk of the delivery probes' keys: no scenario's."""


@dataclass
class Check:
    """One line of the doctor's table."""

    what: str
    ok: bool
    detail: str


def connect(
    hosts: Hosts, names: list[str], config: Callable[[str], zenoh.Config] | None = None
) -> tuple[dict[str, zenoh.Session], list[Check]]:
    """A client session on every named host's router that answers (``config``: a host's
    client config, default plain); a check per host."""
    sessions, checks = {}, []
    for name in names:
        endpoint = hosts.host(name).router
        started = time.monotonic()
        chosen = config(name) if config else zenoh_config.client_config(CONNECT_MS, endpoint)
        try:
            sessions[name] = zenoh.open(chosen)
        except zenoh.ZError:
            why = f"no router answers at {endpoint} within {CONNECT_MS / 1000:.0f} s"
            checks.append(
                Check(f"router {name}", False, f"{why}: is it running, is the port open?")
            )
            continue
        ms = (time.monotonic() - started) * 1000
        checks.append(Check(f"router {name}", True, f"{endpoint} in {ms:.0f} ms"))
    return sessions, checks


def delivery(
    sessions: dict[str, zenoh.Session], pairs: list[tuple[str, str]], timeout_s: float = 3.0
) -> list[Check]:
    """For each (from, to): a probe put on ``from``'s router arrives through ``to``'s."""
    nonce = time.monotonic_ns() % (2**62)
    arrived: dict[tuple[str, str], float] = {}
    lock = threading.Lock()
    subscribers = []
    for sender, receiver in pairs:

        def on_probe(sample: zenoh.Sample, pair: tuple[str, str] = (sender, receiver)) -> None:
            probe = decode(bytes(sample.payload), DeliveryProbe)
            if probe.nonce == nonce:
                with lock:
                    arrived.setdefault(pair, time.monotonic())

        key = keys.doctor(WORLD, sender)
        subscribers.append(sessions[receiver].declare_subscriber(key, on_probe))
    time.sleep(0.3)  # the subscriptions reach the other routers
    sent: dict[str, float] = {}
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline and len(arrived) < len(pairs):
        for sender in dict.fromkeys(s for s, _ in pairs):
            sent.setdefault(sender, time.monotonic())
            probe = DeliveryProbe(host=sender, nonce=nonce)
            sessions[sender].put(keys.doctor(WORLD, sender), encode(probe))
        time.sleep(0.1)
    for subscriber in subscribers:
        subscriber.undeclare()
    checks = []
    for pair in pairs:
        what = f"delivery {pair[0]} → {pair[1]}"
        if pair in arrived:
            ms = (arrived[pair] - sent[pair[0]]) * 1000
            checks.append(Check(what, True, f"arrived in {ms:.1f} ms"))
        else:
            checks.append(Check(what, False, f"0 probes arrived in {timeout_s:.0f} s"))
    return checks


def clock(session: zenoh.Session, world: str, seconds: float = 2.0) -> Check:
    """The sim's clock on ``world`` advances."""
    stamps: list[float] = []
    subscriber = session.declare_subscriber(
        keys.clock(world), lambda s: stamps.append(decode(bytes(s.payload), SimClock).stamp_s)
    )
    time.sleep(seconds)
    subscriber.undeclare()
    if len(stamps) >= 2 and stamps[-1] > stamps[0]:
        return Check(f"clock {world}", True, f"{stamps[0]:.1f} → {stamps[-1]:.1f} sim s")
    return Check(
        f"clock {world}", False, f"{len(stamps)} stamps in {seconds:.0f} s: is the sim running?"
    )


def liveness(session: zenoh.Session, host: str, tokens: list[tuple[str, str, str]]) -> list[Check]:
    """Each expected service's liveliness token is held."""
    checks = []
    for service, robot, world in tokens:
        replies = session.liveliness().get(keys.alive(world, service, robot), timeout=1.0)
        held = any(r.ok for r in replies)
        detail = "alive" if held else f"no liveliness token on {host}: is it running?"
        checks.append(Check(f"{service}/{robot} on {host}", held, detail))
    return checks


def gate_pairs(hosts: Hosts, host: str) -> list[tuple[str, str]]:
    """The delivery a host needs before its services start: to and from every other host."""
    others = [n for n in hosts.hosts if n != host]
    return [(host, o) for o in others] + [(o, host) for o in others]


def all_pairs(names: list[str]) -> list[tuple[str, str]]:
    return list(itertools.permutations(names, 2))


def close(sessions: dict[str, zenoh.Session]) -> None:
    for session in sessions.values():
        session.close()


def summary(checks: list[Check]) -> str:
    """The first failure as one line, or how many checks passed."""
    failed = [c for c in checks if not c.ok]
    if failed:
        return f"{failed[0].what}: {failed[0].detail}" + (
            f" (and {len(failed) - 1} more)" if len(failed) > 1 else ""
        )
    return f"{len(checks)} checks passed"
