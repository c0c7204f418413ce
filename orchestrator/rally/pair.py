"""The two robots of a pass (``--robots A,B``): any two humanoid specs, A the first kicker."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from services.runtime.errors import UserError

DEFAULT = "hoap1,hoap2"


@dataclass(frozen=True)
class Body:
    """A robot of the pass: its name on the bus (its spec's ``name``) and its spec, a name in
    ``sim/robots/`` or a file's absolute path (the services may run elsewhere)."""

    name: str
    spec: str

    @property
    def entry(self) -> str:
        """The sim's ``--robots`` entry of this robot."""
        return f"{self.name}={self.spec}"


Pair = tuple[Body, Body]
DEFAULT_PAIR: Pair = (Body("hoap1", "hoap1"), Body("hoap2", "hoap2"))


def names(pair: Pair) -> tuple[str, str]:
    """The two robots' names, the first kicker first."""
    return pair[0].name, pair[1].name


def body(given: str) -> Body:
    """The robot a spec name or path gives; a UserError when it is no humanoid's spec."""
    from sim import spec as spec_mod

    try:
        found = spec_mod.load(given)
    except spec_mod.SpecError as exc:
        raise UserError(f"--robots: {exc}") from None
    if found.kind != "humanoid":
        raise UserError(f"--robots {given}: the pass is for humanoids, {found.name} is not")
    path = spec_mod.resolve(given)
    named = path == spec_mod.ROBOTS_DIR / f"{given}.toml"
    return Body(found.name, given if named else str(Path(path).resolve()))


def parse(text: str) -> Pair:
    """Two comma-separated robot specs (``hoap1,hoap2``); a one-line UserError otherwise."""
    given = [part.strip() for part in text.split(",")]
    if len(given) != 2 or not all(given):
        raise UserError(f"--robots {text!r}: give two robot specs, e.g. {DEFAULT}")
    first, second = body(given[0]), body(given[1])
    if first.name == second.name:
        raise UserError(f"--robots {text!r}: both are named {first.name}; give two robots")
    return first, second
