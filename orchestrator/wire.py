"""Write the bus's documents: a JSON Schema per message and WIRE.md, the wire format.

WIRE.md's constants, key table, array rules, primitive states and timeouts are read from the
code (keys, topic table, codec, zenoh configuration, sim settings), so they cannot drift. It
lives here, above the contract, because it describes the router and the sim too.
"""

from __future__ import annotations

import tomllib
from collections import defaultdict
from collections.abc import Callable
from pathlib import Path
from typing import Any, get_args

import msgpack
from pydantic import TypeAdapter

from orchestrator.wire_template import STATE_MEANINGS, TEMPLATE
from schemas import keys
from schemas.acl import PUBLISHES
from schemas.base import Name
from schemas.codec import MAX_PAYLOAD_BYTES
from schemas.commands import PrimitiveState
from schemas.export import export_schemas
from schemas.ndarray import MAX_ARRAY_BYTES, WIRE_DTYPES, Array
from schemas.topics import BRAIN_SERVICES, TOPICS, all_models
from services.runtime import zenoh_config
from sim import spec as spec_mod
from sim.service import SimSettings
from sim.unreadable import refusal
from sim.world import WORLDS_DIR, load_world

ROOT = Path(__file__).resolve().parents[1]


def _named(function: Callable[..., str]) -> str:
    """A key function's key with each variable chunk named: ``vm/<world>/robot/<robot>/cmd``."""
    code = function.__code__
    names = code.co_varnames[: code.co_argcount]
    key = function(*[f"__{n}__" for n in names])
    for name in names:
        key = key.replace(f"__{name}__", f"<{name}>")
    return key


def _cell(names: frozenset[str]) -> str:
    return ", ".join("every service" if n == "*" else n for n in sorted(names))


def _key_table() -> str:
    rows = [
        "| name | key | model | queryable | published by | read by |",
        "| --- | --- | --- | --- | --- | --- |",
    ]
    for t in TOPICS:
        rows.append(
            f"| {t.name} | `{_named(t.key)}` | {t.model.__name__} | "
            f"{'yes' if t.queryable else 'no'} | {_cell(t.publishers)} | {_cell(t.subscribers)} |"
        )
    return "\n".join(rows)


def _array_table() -> str:
    yes = {True: "yes", False: "no"}

    def dtypes(names: tuple[str, ...]) -> str:  # a `|` in a table cell must be escaped
        return ", ".join(f"`{d}`".replace("|", "\\|") for d in names)

    rows = [
        "| message.field | shape | dtype | NaN | ±inf | empty `[0]` allowed |",
        "| --- | --- | --- | --- | --- | --- |",
    ]
    for model in all_models():
        for name, field in model.model_fields.items():
            spec = next((m for m in field.metadata if isinstance(m, Array)), None)
            if spec is None:
                continue
            shape = "any" if spec.shape is None else " × ".join(str(d) for d in spec.shape)
            rows.append(
                f"| {model.__name__}.{name} | {shape} | {dtypes(spec.dtypes)}"
                f" | {yes[spec.allow_nan]} | {yes[spec.allow_inf]} | {yes[spec.may_be_empty]} |"
            )
    return "\n".join(rows)


def _zenoh_requirement() -> str:
    """The zenoh version the services run, from pyproject.toml (``1.x`` when it is absent)."""
    pyproject = ROOT / "pyproject.toml"
    if pyproject.is_file():
        deps = tomllib.loads(pyproject.read_text())["project"]["dependencies"]
        found = next((d for d in deps if d.startswith("eclipse-zenoh")), None)
        if found:
            return f"zenoh 1.x protocol; the services run `{found}`"
    return "zenoh 1.x protocol"


def _client_json5() -> str:
    """The loopback client configuration of the services, as JSON5 at the default endpoint."""
    conf = zenoh_config.client_config()
    return (
        "{\n"
        f"  mode: {conf.get_json('mode')},\n"
        f'  connect: {{ endpoints: ["{zenoh_config.DEFAULT_ENDPOINT}"], '
        f"timeout_ms: {conf.get_json('connect/timeout_ms')} }},\n"
        f"  scouting: {{ multicast: {{ enabled: {conf.get_json('scouting/multicast/enabled')} }}, "
        f"gossip: {{ enabled: {conf.get_json('scouting/gossip/enabled')} }} }},\n"
        "}"
    )


def _sim_defaults() -> dict[str, Any]:
    """The sim's settings as it runs when no option is given."""
    fields = SimSettings.model_fields
    return {name: fields[name].default for name in fields}


def _invalid_example() -> str:
    """The sim's reason for refusing a command with a NaN parameter."""
    command = {"seq": 1, "robot": "hoap1", "primitive": "forward_walk_left"}
    payload = msgpack.packb({**command, "params": {"stride": float("nan"), "drift": 0.5}})
    status = refusal(keys.cmd("w", "hoap1"), payload)
    if status is None:
        raise ValueError("the sim does not answer a command with a NaN parameter")
    return status.reason


def _proprio_periods() -> str:
    """Each shipped body's proprioception period: ``0.05 s for `hoap1`, `hoap2`; ...``."""
    bodies: defaultdict[float, list[str]] = defaultdict(list)
    for path in sorted(spec_mod.ROBOTS_DIR.glob("*.toml")):
        bodies[spec_mod.load(path).proprio_period_s].append(f"`{path.stem}`")
    return "; ".join(f"{period:g} s for {', '.join(names)}" for period, names in bodies.items())


def _layouts() -> dict[str, list[tuple[str, str]]]:
    """Each shipped layout's robots as ``(name, spec)``."""
    return {
        path.stem: [(r.name, r.spec) for r in load_world(path).robots]
        for path in sorted(WORLDS_DIR.glob("*.toml"))
    }


def _layout_table(layouts: dict[str, list[tuple[str, str]]]) -> str:
    rows = ["| layout | robots |", "| --- | --- |"]
    for name, robots in layouts.items():
        rows.append(f"| `{name}` | {', '.join(f'`{r}` ({s})' for r, s in robots)} |")
    return "\n".join(rows)


def _one_robot_commands(layouts: dict[str, list[tuple[str, str]]]) -> str:
    """A sim command per robot of the shipped layouts that serves that robot alone."""
    lines = []
    for name, robots in layouts.items():
        for robot, spec in robots:
            narrowed = f" --robots {robot}" if len(robots) > 1 else ""
            lines.append((f"python -m sim --world mine --layout {name}{narrowed}", robot, spec))
    width = max(len(command) for command, _, _ in lines)
    return "\n".join(f"{c:<{width}}  # one robot: {r} ({s})" for c, r, s in lines)


def _mib(size: int) -> str:
    return f"{size / 2**20:g} MiB"


def wire_text() -> str:
    """WIRE.md, filled from the code."""
    states = get_args(PrimitiveState)
    missing = [s for s in states if s not in STATE_MEANINGS]
    if missing:
        raise ValueError(f"STATE_MEANINGS lacks {missing}")
    sim = _sim_defaults()
    layouts = _layouts()
    compose = ROOT / "compose" / "zenoh"
    files = sorted(p.name for p in compose.glob("*.json5")) if compose.is_dir() else []
    return TEMPLATE.format(
        zenoh=_zenoh_requirement(),
        endpoint=zenoh_config.DEFAULT_ENDPOINT,
        endpoint_env=zenoh_config.ENDPOINT_ENV,
        config_env=zenoh_config.CONFIG_ENV,
        client_json5=_client_json5(),
        connect_timeout=zenoh_config.client_config().get_json("connect/timeout_ms"),
        compose_files=", ".join(f"`{f}`" for f in files) or "none",
        dtypes=", ".join(f"`{d}`" for d in WIRE_DTYPES),
        max_payload=_mib(MAX_PAYLOAD_BYTES),
        max_array=_mib(MAX_ARRAY_BYTES),
        arrays=_array_table(),
        root=keys.ROOT,
        brains=", ".join(f"`{b}`" for b in sorted(BRAIN_SERVICES)),
        chunk=TypeAdapter(Name).json_schema()["pattern"],
        key_table=_key_table(),
        models="\n".join(f"- `{m.__name__}.schema.json`" for m in all_models()),
        states="\n".join(f"- `{s}`: {STATE_MEANINGS[s]}" for s in states),
        camera=_named(keys.camera),
        proprio=_named(keys.proprio),
        status=_named(keys.primitive_status),
        cmd=_named(keys.cmd),
        description=_named(keys.description),
        alive=_named(keys.alive),
        health=_named(keys.health),
        sim_alive=keys.alive("__world__", "sim", sim["robot"]).replace("__world__", "<world>"),
        silent=f"{sim['silent_timeout_s']:g}",
        startup=f"{sim['startup_timeout_s']:g}",
        max_primitive=f"{sim['max_primitive_s']:g}",
        hold=f"{sim['hold_s']:g}",
        invalid_example=_invalid_example(),
        proprio_periods=_proprio_periods(),
        cmd_identities=", ".join(
            f"`{k}`" for k in sorted(BRAIN_SERVICES) if "cmd" in PUBLISHES.get(k, ())
        ),
        default_layout=f"`{sim['layout']}`",
        layouts=_layout_table(layouts),
        specs=", ".join(f"`{p.stem}`" for p in sorted(spec_mod.ROBOTS_DIR.glob("*.toml"))),
        one_robot_commands=_one_robot_commands(layouts),
    )


def export(folder: Path) -> list[Path]:
    """Write every schema and WIRE.md into ``folder``; return the files written."""
    written = export_schemas(folder)
    wire = folder / "WIRE.md"
    wire.write_text(wire_text())
    return [*written, wire]
