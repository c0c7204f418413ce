"""The graph across machines: one host's share for `visuomotor up --host`, and the `doctor` and
`certs` commands (importable at no cost; the work loads on run).

In secure mode (``--secure DIR`` or the hosts file's ``secure``, the folder `visuomotor certs`
made) a host's router speaks only mutual TLS with the access rules, on the same address and
port as its plain endpoint, and each process connects as its own identity: the sim as
``sim``, a robot's brain service as ``<service>-<robot>`` (``vision-hoap1``), probes and the
doctor as ``experimenter``.
"""

from __future__ import annotations

import json
import os
import shlex
from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer
from rich.console import Console
from rich.table import Table

from orchestrator.paths import DEFAULT_COMPOSE, DEFAULT_HOSTS
from services.runtime.errors import UserError

if TYPE_CHECKING:
    import zenoh

    from orchestrator.compose import Project
    from orchestrator.hosts import Hosts

HostsOpt = Annotated[Path, typer.Option("--hosts", help="Which process runs on which host.")]
SecureOpt = Annotated[
    Path | None, typer.Option(help="Secure mode with the certificates here (visuomotor certs).")
]
console = Console()


def _identity(project: Project, process: str) -> str | None:
    from orchestrator.hosts import token
    from schemas import acl

    found = token(project, process)
    if found is None:
        return None
    service, robot, _ = found
    return acl.identity(acl.kind_of(service), robot)


def _client_file(secure: Path, layout: Hosts, host: str, identity: str) -> Path:
    """A client config of ``identity`` for ``host``'s secure router, written under ``secure``."""
    from services.runtime import zenoh_config

    folder = secure / "hosts" / host
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / f"client-{identity}.json5"
    config = zenoh_config.secure_client_json(secure.resolve(), identity, layout.secure_router(host))
    path.write_text(json.dumps(config, indent=2) + "\n")
    return path


def on_host(
    project: Project,
    hosts_file: Path,
    host: str,
    only: list[str] | None,
    exclude: list[str] | None,
    secure: Path | None = None,
) -> tuple[Project, list[str], list[str]]:
    """One host's share: its router (healthy once delivery to and from the other hosts is
    checked) and processes, the other hosts' left out; the environment points at its router."""
    from orchestrator import hosts
    from orchestrator.compose import ExecProbe

    layout = hosts.load(hosts_file)
    layout.check(project)
    secure = secure or layout.secure
    os.environ.update(layout.env(host))
    processes = dict(project.processes)
    router = processes["router"]
    gate = f"visuomotor doctor --hosts {shlex.quote(str(hosts_file))} --gate {host}"
    if secure is not None:
        gate += f" --secure {shlex.quote(str(secure))}"
        others = [layout.secure_router(n) for n in layout.hosts if n != host]
        command = ["visuomotor", "router", "--secure", str(secure), "--name", f"router-{host}"]
        command += ["--listen", layout.secure_router(host)]
        command += [f"--connect={o}" for o in others]
        router = router.model_copy(update={"command": shlex.join(command)})
        probes = _client_file(secure, layout, host, "experimenter")
        os.environ["VM_ZENOH_CONFIG"] = str(probes)
        for name in layout.host(host).processes:
            identity = _identity(project, name)
            if identity is not None:
                config = f"VM_ZENOH_CONFIG={_client_file(secure, layout, host, identity)}"
                environment = [*processes[name].environment, config]
                processes[name] = processes[name].model_copy(update={"environment": environment})
    probe = router.readiness_probe
    if probe is not None:
        gated = probe.model_copy(update={"exec": ExecProbe(command=gate), "timeout_seconds": 15})
        router = router.model_copy(update={"readiness_probe": gated})
    processes["router"] = router
    project = project.model_copy(update={"processes": processes})
    chosen = [*(only or layout.host(host).processes), "router"]
    return project, chosen, list(exclude or []) + layout.elsewhere(host)


def _config(layout: Hosts, name: str, secure: Path | None) -> zenoh.Config:
    from orchestrator import doctor
    from services.runtime import zenoh_config

    if secure is None:
        return zenoh_config.client_config(doctor.CONNECT_MS, layout.host(name).router)
    endpoint = layout.secure_router(name)
    return zenoh_config.secure_client_config(
        secure.resolve(), "experimenter", endpoint, doctor.CONNECT_MS
    )


def _golden() -> None:
    """Whether this machine learns the committed golden bytes; exit 1 when it does not."""
    from orchestrator import golden

    fixture = golden.load()
    console.print(f"learning the golden runs in process, seed {fixture['seed']} ...")
    differs = golden.compare(golden.learn(seed=fixture["seed"]), fixture)
    table = Table("golden run", "same bytes", "files that differ")
    for scenario, files in differs.items():
        table.add_row(scenario, "[red]NO[/red]" if files else "yes", ", ".join(files[:4]))
    console.print(table)
    if any(differs.values()):
        made = ", ".join(f"{k} {v}" for k, v in fixture["made_with"].items())
        raise UserError(f"doctor --golden: this machine learns other bytes (the fixture: {made})")


def register(app: typer.Typer) -> None:
    """Add ``doctor`` and ``certs``."""

    @app.command()
    def doctor(
        hosts_file: HostsOpt = DEFAULT_HOSTS,
        file: Annotated[Path, typer.Option("--file", "-f", help="Compose file.")] = DEFAULT_COMPOSE,
        gate: Annotated[
            str | None, typer.Option(help="Only the delivery to and from this host (up's gate).")
        ] = None,
        secure: SecureOpt = None,
        golden: Annotated[
            bool,
            typer.Option(
                "--golden",
                help="Instead: learn the golden runs here and compare their bytes with "
                "orchestrator/golden.json (a few minutes).",
            ),
        ] = False,
    ) -> None:
        """Check the split graph: routers reachable, probes delivered between every two hosts,
        the sim's clock advancing, each expected service alive; a table, exit 1 on a failure."""
        from orchestrator import compose, hosts
        from orchestrator import doctor as checks_of

        if golden:
            _golden()
            return
        layout = hosts.load(hosts_file)
        secure = secure or layout.secure
        names = list(layout.hosts)
        sessions, checks = checks_of.connect(layout, names, lambda n: _config(layout, n, secure))
        try:
            if gate is not None:
                layout.host(gate)
                if len(sessions) == len(names):
                    checks += checks_of.delivery(sessions, checks_of.gate_pairs(layout, gate))
                if not all(c.ok for c in checks):
                    why = checks_of.summary(checks)
                    raise UserError(f"no delivery yet for host {gate}: {why}")
                return
            checks += checks_of.delivery(sessions, checks_of.all_pairs(list(sessions)))
            tokens = layout.expected_tokens(compose.load(file))
            for name, expected in tokens.items():
                if name in sessions:
                    checks += checks_of.liveness(sessions[name], name, expected)
            worlds = sorted({w for found in tokens.values() for s, _, w in found if s == "sim"})
            for world in worlds:
                checks.append(checks_of.clock(next(iter(sessions.values())), world))
        finally:
            checks_of.close(sessions)
        table = Table("check", "ok", "detail")
        for check in checks:
            table.add_row(check.what, "yes" if check.ok else "[red]NO[/red]", check.detail)
        console.print(table)
        if not all(c.ok for c in checks):
            raise UserError(f"doctor: {checks_of.summary(checks)}")

    @app.command("certs")
    def make_certs(
        folder: Annotated[Path, typer.Argument(help="Where the CA, keys and configs go.")],
        robots: Annotated[str, typer.Option(help="Comma-separated robots, one brain each.")] = (
            "hoap1,hoap2,mobile"
        ),
        hosts_file: Annotated[
            Path | None, typer.Option("--hosts", help="A router certificate for each host.")
        ] = None,
        host: Annotated[
            list[str] | None,
            typer.Option(help="A host's router as NAME=ADDRESS[,ADDRESS] (repeatable)."),
        ] = None,
        router_endpoint: Annotated[
            str, typer.Option("--router", help="The endpoint the client configs connect to.")
        ] = "tls/localhost:7447",
        days: Annotated[int, typer.Option(min=1, help="How long they are valid.")] = 365,
    ) -> None:
        """Make secure mode's certificates (a CA, one per identity and host router) and a
        client config per identity; print what was written."""
        from orchestrator import certs, hosts

        routers: dict[str, tuple[str, ...]] = {"local": ()}
        if hosts_file is not None:
            layout = hosts.load(hosts_file)
            routers |= {name: (layout.address(name),) for name in layout.hosts}
        for entry in host or []:
            name, _, addresses = entry.partition("=")
            if not name or not addresses:
                raise UserError(f"--host {entry!r}: it takes NAME=ADDRESS, e.g. sim=192.168.1.10")
            routers[name] = tuple(a for a in addresses.split(",") if a)
        chosen = tuple(r for r in robots.split(",") if r)
        for path in certs.make(folder, chosen, routers, router_endpoint, days):
            typer.echo(str(path))
