"""Hosts: which compose processes run on which machine, and where each machine's router listens.

One TOML file names every host with its router's endpoint and its processes
(``compose/hosts.toml`` splits the pass graph over ``sim``, ``hoap1`` and ``hoap2``). On each
host, ``visuomotor up --hosts FILE --host NAME`` runs a router on the host's endpoint,
connected to the other hosts' routers, and the host's processes as its clients.
"""

from __future__ import annotations

import itertools
import os
import tomllib
from pathlib import Path

from pydantic import BaseModel, ConfigDict, Field

from orchestrator.compose import Project, service_command, words
from services.runtime import zenoh_config


class Host(BaseModel):
    """One machine of the graph."""

    model_config = ConfigDict(extra="forbid")

    router: str = Field(
        description="Where this host's router listens; its clients and the "
        "other hosts' routers connect there, e.g. tcp/192.168.1.10:7447."
    )
    processes: list[str] = Field(description="The compose processes that run here.")


class Hosts(BaseModel):
    """Every host of a split graph."""

    model_config = ConfigDict(extra="forbid")

    hosts: dict[str, Host]
    secure: Path | None = Field(
        default=None,
        description="Secure mode's certificates (made by `visuomotor certs`), relative to "
        "the hosts file; `up` and `doctor` use them unless `--secure` says otherwise.",
    )

    def host(self, name: str) -> Host:
        if name not in self.hosts:
            raise ValueError(f"no host {name!r}; the hosts: {', '.join(self.hosts)}")
        return self.hosts[name]

    def env(self, name: str) -> dict[str, str]:
        """The environment of a host's router and processes: its endpoint, the others'."""
        others = [h.router for n, h in self.hosts.items() if n != name]
        return {
            zenoh_config.ENDPOINT_ENV: self.host(name).router,
            zenoh_config.ROUTER_CONNECT_ENV: ",".join(others),
        }

    def elsewhere(self, name: str) -> list[str]:
        """The processes the other hosts run (left out here)."""
        return [p for n, h in self.hosts.items() if n != name for p in h.processes]

    def check(self, project: Project) -> None:
        """Every named process exists and runs on one host only."""
        named = [p for h in self.hosts.values() for p in h.processes]
        unknown = sorted(set(named) - set(project.processes))
        if unknown:
            raise ValueError(f"hosts name no such process: {', '.join(unknown)}")
        twice = sorted({p for p in named if named.count(p) > 1})
        if twice:
            raise ValueError(f"hosts run a process twice: {', '.join(twice)}")

    def expected_tokens(self, project: Project) -> dict[str, list[tuple[str, str, str]]]:
        """Host → the (service, robot, world) liveliness tokens its services declare."""
        found: dict[str, list[tuple[str, str, str]]] = {}
        for name, host in self.hosts.items():
            tokens = [token(project, p) for p in host.processes]
            found[name] = [t for t in tokens if t is not None]
        return found

    def secure_router(self, name: str) -> str:
        """A host's router endpoint in secure mode: TLS on the same address and port."""
        return self.host(name).router.replace("tcp/", "tls/", 1)

    def address(self, name: str) -> str:
        """The address part of a host's router endpoint (its certificate's alternative name)."""
        return self.host(name).router.split("/", 1)[-1].rsplit(":", 1)[0]


def token(project: Project, process: str) -> tuple[str, str, str] | None:
    """The (service, robot, world) liveliness token a process's service declares, read from
    its command line as the launcher expands it (the sim's robot is ``all``); None for no
    service of ours."""
    found = service_command(words(project, process, os.environ))
    if found is None:
        return None
    service, args = found
    options = {a[2:]: b for a, b in itertools.pairwise(args) if a.startswith("--")}
    robot = "all" if service == "sim" else options.get("robot", "")
    return service, robot, options.get("world", "default")


def load(path: Path) -> Hosts:
    """A hosts file (its ``secure`` folder made relative to it); a clear error when it is
    missing or wrong."""
    if not path.is_file():
        raise FileNotFoundError(f"hosts file {path} does not exist")
    layout = Hosts.model_validate(tomllib.loads(path.read_text()))
    if layout.secure is not None:
        layout.secure = path.parent / layout.secure
    return layout
