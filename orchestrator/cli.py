"""The `visuomotor` command: launch the graph, inspect the bus, run services and scenarios."""

from __future__ import annotations

import json
import threading
import time
from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer
from rich.console import Console
from rich.table import Table

from orchestrator import machines
from orchestrator.approach import commands as approach_commands
from orchestrator.kick import commands as kick_commands
from orchestrator.paths import DEFAULT_COMPOSE, DEFAULT_HOSTS
from orchestrator.rally import commands as rally_commands
from orchestrator.sketch import commands as sketch_commands
from orchestrator.trap import commands as trap_commands
from services.runtime.errors import UserError

if TYPE_CHECKING:
    from orchestrator.inspect import KeyRate
    from services.runtime.zenoh_bus import ZenohBus

app = typer.Typer(help=__doc__, no_args_is_help=True, add_completion=False, rich_markup_mode=None)
schemas_app = typer.Typer(help="Message schemas.", no_args_is_help=True)
probe_app = typer.Typer(help="Readiness probes for the compose file.", no_args_is_help=True)
app.add_typer(schemas_app, name="schemas")
app.add_typer(probe_app, name="probe")
app.add_typer(sketch_commands.run_app, name="run")
approach_commands.register(sketch_commands.eval_app)
kick_commands.register(sketch_commands.eval_app)
trap_commands.register(sketch_commands.eval_app)
rally_commands.register(sketch_commands.run_app, sketch_commands.eval_app)
machines.register(app)
app.add_typer(sketch_commands.eval_app, name="eval")
console = Console()

ZenohOpt = Annotated[
    Path | None, typer.Option("--zenoh-config", help="Zenoh JSON5 config (else $VM_ZENOH_CONFIG).")
]
WorldOpt = Annotated[str, typer.Option(help="World name (second key chunk).")]


def _bus(config: Path | None) -> ZenohBus:
    from services.runtime.zenoh_bus import client_bus

    return client_bus(config)


@app.command()
def up(
    file: Annotated[Path, typer.Option("--file", "-f", help="Compose file.")] = DEFAULT_COMPOSE,
    only: Annotated[list[str] | None, typer.Option(help="Run only these (and their deps).")] = None,
    exclude: Annotated[
        list[str] | None, typer.Option("--except", help="Leave these out (run elsewhere).")
    ] = None,
    swap: Annotated[
        list[str] | None, typer.Option(help="NAME=COMMAND: run another command for NAME.")
    ] = None,
    hosts_file: machines.HostsOpt = DEFAULT_HOSTS,
    host: Annotated[
        str | None, typer.Option(help="Run this host's router and processes (--hosts).")
    ] = None,
    secure: machines.SecureOpt = None,
) -> None:
    """Run the compose graph with the built-in launcher (like `process-compose up`); with
    --host, one host's share of a graph split over machines, once delivery is checked."""
    import signal

    from orchestrator import compose
    from orchestrator.launcher import Launcher

    bad = [s for s in swap or [] if "=" not in s or not s.split("=", 1)[1].strip()]
    if bad:
        raise UserError(
            f"--swap {bad[0]!r}: it takes NAME=COMMAND, e.g. "
            "--swap 'vision-mobile=python -m services.vision --world sketch --robot mobile'"
        )
    swaps = dict(s.split("=", 1) for s in swap or [])
    project = compose.load(file)
    unknown = sorted((set(only or []) | set(exclude or []) | set(swaps)) - set(project.processes))
    if unknown:
        raise UserError(
            f"no process {', '.join(unknown)} in {file}; its processes: "
            f"{', '.join(project.processes)}"
        )
    if host is not None:
        project, only, exclude = machines.on_host(project, hosts_file, host, only, exclude, secure)
    launcher = Launcher(project, only=only, exclude=exclude, swaps=swaps)
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda *_: launcher.stop())
    raise typer.Exit(launcher.run())


#: Service commands: name → (module with ``main(settings)``, its settings class).
SERVICES: dict[str, tuple[str, str]] = {
    "sim": ("sim.service", "SimSettings"),
    "vision": ("services.vision.service", "VisionSettings"),
    "learner": ("services.learner.service", "LearnerSettings"),
    "qlearner": ("services.qlearner.service", "QLearnerSettings"),
    "selector": ("services.selector.service", "SelectorSettings"),
}


def _service_command(name: str, module: str, settings_name: str) -> None:
    @app.command(
        name,
        help=f"Run the {name} service; options are its settings (`visuomotor {name} --help`).",
        context_settings={"allow_extra_args": True, "ignore_unknown_options": True},
        add_help_option=False,
    )
    def run_service(ctx: typer.Context) -> None:
        import importlib

        from services.runtime.entry import settings_from_args

        mod = importlib.import_module(module)
        settings_cls = getattr(mod, settings_name)
        mod.main(settings_from_args(settings_cls, ctx.args, f"visuomotor {name}"))


for _name, (_module, _settings) in SERVICES.items():
    _service_command(_name, _module, _settings)


@app.command()
def snap(
    out: Annotated[Path, typer.Argument(help="PNG file to write.")],
    robot: Annotated[str, typer.Option(help="Robot spec name (sim/robots/) or TOML path.")],
    seed: Annotated[int, typer.Option(help="World seed (texture, layout).")] = 0,
    layout: Annotated[str | None, typer.Option(help="World layout (default: the body's).")] = None,
) -> None:
    """Save one camera frame of ROBOT at its start pose."""
    from sim.snap import snap as take

    console.print(f"wrote {take(robot, out, seed=seed, layout=layout)}")


@app.command()
def router(
    config: Annotated[
        Path | None,
        typer.Option(help="A router's zenoh JSON5 config (else $VM_ZENOH_ROUTER_CONFIG)."),
    ] = None,
    secure: Annotated[
        Path | None,
        typer.Option(help="Secure mode: TLS and access control with the certificates here."),
    ] = None,
    name: Annotated[str, typer.Option(help="Secure mode: this router's certificate.")] = (
        "router-local"
    ),
    listen: Annotated[
        list[str] | None, typer.Option(help="Secure mode: where to listen (repeatable).")
    ] = None,
    connect: Annotated[
        list[str] | None, typer.Option(help="Secure mode: other hosts' routers (repeatable).")
    ] = None,
) -> None:
    """Run the zenoh router: on loopback ($VM_ZENOH_ENDPOINT, default tcp/127.0.0.1:7447), or
    as a router's config file says (compose/zenoh/router-lan.json5 listens on the LAN)."""
    from services.runtime import router as zrouter
    from services.runtime import zenoh_config

    if secure is None:
        zrouter.serve(zenoh_config.load_router(config))
        return
    from orchestrator import certs
    from schemas import acl

    if not (secure / f"{certs.CA}.pem").is_file():
        raise UserError(f"--secure {secure}: no ca.pem there; make one with `visuomotor certs`")
    control = acl.access_control(certs.client_identities(secure), certs.router_names(secure))
    chosen = zenoh_config.secure_router_config(
        secure.resolve(), name, listen or ["tls/localhost:7447"], connect or [], control
    )
    zrouter.serve(chosen, log_denials=True)


@probe_app.command("router")
def probe_router() -> None:
    """Exit 0 when a probe put through the loopback router arrives at a second client."""
    from orchestrator import probe

    why = probe.router_delivers()
    if why is not None:
        raise UserError(f"router: {why}")


@probe_app.command("alive")
def probe_alive(
    service: str, robot: str, world: WorldOpt = "default", zenoh: ZenohOpt = None
) -> None:
    """Exit 0 when SERVICE for ROBOT holds its liveliness token."""
    from orchestrator import probe

    raise typer.Exit(0 if probe.alive(service, robot, world, zenoh) else 1)


@schemas_app.command("export")
def schemas_export(folder: Path) -> None:
    """Write a JSON Schema per message and WIRE.md (the wire format) into FOLDER."""
    from orchestrator.wire import export

    for path in export(folder):
        console.print(f"wrote {path}")


def _rate_table(rows: list[KeyRate]) -> Table:
    table = Table("key", "model", "msgs", "Hz", "KiB/s")
    for r in rows:
        table.add_row(
            r.key,
            r.model,
            str(r.messages),
            f"{r.hz:.1f}",
            f"{r.bytes / 1024 * r.hz / max(r.messages, 1):.1f}",
        )
    return table


@app.command()
def demo(
    seed: Annotated[int, typer.Option(help="One seed gives one run.")] = 0,
    max_sim_s: Annotated[
        float, typer.Option(min=1.0, help="Sim seconds of rally (the demo's time budget).")
    ] = 300.0,
) -> None:
    """The main job: the face-to-face pass. Both humanoids learn everything from scratch at
    once, then rally; the report and its figures are written (`visuomotor run pass`)."""
    from orchestrator.rally.run import run_pass, where

    budget = {"babble": 500, "kicks": 30, "rolls": 40}
    path, result = run_pass(seed, None, 20, max_sim_s, budget)
    typer.echo(where(path))
    typer.echo(json.dumps(result["rally"]))


@app.command()
def topics(
    world: WorldOpt = "*",
    seconds: Annotated[float, typer.Option(help="How long to listen (0: until Ctrl-C).")] = 3.0,
    zenoh: ZenohOpt = None,
) -> None:
    """List live keys with their rates, like `ros2 topic hz`."""
    from rich.live import Live

    from orchestrator import inspect
    from schemas import keys

    bus = _bus(zenoh)
    try:
        meter = inspect.RateMeter(bus, keys.everything(world))
        end = time.monotonic() + seconds if seconds > 0 else float("inf")
        with Live(_rate_table([]), console=console, refresh_per_second=2) as live:
            while time.monotonic() < end:
                time.sleep(0.5)
                live.update(_rate_table(meter.rates()))
    except KeyboardInterrupt:
        pass
    finally:
        bus.close()


@app.command()
def echo(
    key: Annotated[str, typer.Argument(help="Key expression, wildcards allowed.")],
    count: Annotated[int, typer.Option(help="Stop after this many (0: never).")] = 0,
    zenoh: ZenohOpt = None,
) -> None:
    """Decode and print messages on KEY."""
    from orchestrator import inspect

    bus, seen, done = _bus(zenoh), [0], threading.Event()

    def show(sample_key: str, payload: bytes) -> None:
        message = inspect.decode_any(sample_key, payload)
        console.print(
            f"[bold]{sample_key}[/bold]", json.dumps(inspect.summarize(message), default=str)
        )
        seen[0] += 1
        if count and seen[0] >= count:
            done.set()

    try:
        bus.subscribe(key, show)
        while not done.wait(0.2):  # a timed wait lets Ctrl-C through
            pass
    except KeyboardInterrupt:
        pass
    finally:
        bus.close()


@app.command()
def record(
    out: Annotated[Path, typer.Argument(help="MCAP file to write.")],
    world: WorldOpt = "*",
    duration_s: Annotated[
        float, typer.Option("--duration-s", help="Stop after this long (0: at Ctrl-C).")
    ] = 0.0,
    zenoh: ZenohOpt = None,
) -> None:
    """Record every key of WORLD into an MCAP file (see docs/record-replay.md)."""
    from orchestrator.record import BusRecording, Recorder

    if not out.parent.is_dir():
        typer.echo(f"record: {out.parent} is not a folder", err=True)
        raise typer.Exit(2)
    bus = _bus(zenoh)
    recorder = Recorder(out)
    recording = BusRecording(recorder, bus, world)
    end = time.monotonic() + duration_s if duration_s > 0 else float("inf")
    try:
        while time.monotonic() < end:
            time.sleep(min(0.5, max(0.0, end - time.monotonic())))
            recording.describe()
    except KeyboardInterrupt:
        pass
    finally:
        recording.close()
        bus.close()
        recorder.close()
    table = Table("key", "messages")
    for key, count in sorted(recorder.written.items()):
        table.add_row(key, str(count))
    console.print(table)
    skipped = sum(recorder.skipped.values())
    console.print(f"wrote {sum(recorder.written.values())} messages to {out}, skipped {skipped}")


@app.command("replay")
def replay_command(
    file: Annotated[Path, typer.Argument(help="MCAP recording.")],
    only: Annotated[
        str, typer.Option(help="A compose process (vision-mobile) or SERVICE-ROBOT to replay.")
    ],
    store_dir: Annotated[
        Path | None,
        typer.Option(help="The run's models folder, for a service that reads announced models."),
    ] = None,
    compose_file: Annotated[
        Path, typer.Option("--file", "-f", help="Compose file naming the processes.")
    ] = DEFAULT_COMPOSE,
) -> None:
    """Feed one service its recorded inputs; print per output key whether it said the same.

    Exit 0 when every output is identical, 1 when one differs (see docs/record-replay.md).
    """
    from orchestrator import replay

    try:
        recording = replay.read(file)
        target = replay.target(only, compose_file, recording)
        result = replay.replay(recording, target, store_dir)
    except ValueError as exc:  # ReplayError, or a recording or name that does not validate
        typer.echo(f"replay: {exc}", err=True)
        raise typer.Exit(2) from None
    print(json.dumps(result))
    raise typer.Exit(0 if result["identical"] else 1)


@app.command()
def health(world: WorldOpt = "*", zenoh: ZenohOpt = None) -> None:
    """Show the counters of every live service."""
    from orchestrator import inspect

    bus = _bus(zenoh)
    try:
        table = Table(
            "service", "robot", "pid", "up s", "recv", "pub", "dropped", "errors", "last error"
        )
        for h in inspect.healths(bus, world):
            if isinstance(h, str):
                table.add_row(h)
                continue
            table.add_row(
                h.service,
                h.robot,
                str(h.pid),
                f"{h.uptime_s:.0f}",
                str(h.received),
                str(h.published),
                str(h.dropped_invalid),
                str(h.handler_errors),
                h.last_error[:60],
            )
        console.print(table)
    finally:
        bus.close()


def main() -> None:
    """The ``visuomotor`` command; a user's mistake prints one line and exits with 2."""
    from services.runtime.errors import exit_on_user_error

    exit_on_user_error("visuomotor", lambda: app(prog_name="visuomotor"))


if __name__ == "__main__":
    main()
