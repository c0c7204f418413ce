"""Secure mode beside plain on one machine, for measuring what it costs: a plain router and a
secure one (mutual TLS, the access rules for the given identities), certificates made on the
spot in a temporary folder."""

from __future__ import annotations

import json
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

import zenoh

from orchestrator.certs import make
from schemas import acl
from services.runtime import zenoh_config


@dataclass(frozen=True)
class Legs:
    """Where the two routers listen, and the certificates of every identity."""

    plain: str
    secure: str
    certs: Path

    def client(self, leg: str, identity: str) -> dict[str, object]:
        """The JSON config of a client of the ``plain`` or the ``secure`` router."""
        if leg == "plain":
            return zenoh_config.client_json(-1, self.plain)
        return zenoh_config.secure_client_json(self.certs, identity, self.secure)

    def config(self, leg: str, identity: str) -> zenoh.Config:
        return zenoh.Config.from_json5(json.dumps(self.client(leg, identity)))


@contextmanager
def side_by_side(robots: tuple[str, ...], plain_port: int, secure_port: int) -> Iterator[Legs]:
    """Both routers running, until the block ends."""
    with tempfile.TemporaryDirectory() as tmp:
        legs = Legs(f"tcp/127.0.0.1:{plain_port}", f"tls/localhost:{secure_port}", Path(tmp))
        make(legs.certs, robots, {"local": ()}, legs.secure)
        control = acl.access_control(acl.identities(robots), [])
        secure = zenoh_config.secure_router_config(
            legs.certs, "router-local", [legs.secure], [], control
        )
        plain = zenoh_config.router_config(legs.plain, [])
        routers = [zenoh.open(secure), zenoh.open(plain)]
        try:
            yield legs
        finally:
            for router in routers:
                router.close()
