"""A service's command line: its settings class is its options (pydantic-settings' CLI)."""

from __future__ import annotations

import sys
from collections.abc import Callable, Sequence
from typing import TypeVar

from pydantic_settings import BaseSettings

from services.runtime.errors import exit_on_user_error

S = TypeVar("S", bound=BaseSettings)


def settings_from_args(settings_cls: type[S], args: Sequence[str], prog: str) -> S:
    """``settings_cls`` from environment variables, overridden by ``--kebab-case`` options."""
    return settings_cls(
        _cli_parse_args=list(args),  # type: ignore[call-arg]
        _cli_prog_name=prog,  # type: ignore[call-arg]
        _cli_kebab_case=True,  # type: ignore[call-arg]
        _cli_implicit_flags=True,  # type: ignore[call-arg]
    )


def run(main: Callable[[S], None], settings_cls: type[S], prog: str) -> None:
    """Parse this process's arguments into settings and run ``main`` with them; a mistake in
    them (or in the files they name) ends the process with one line and exit code 2."""
    exit_on_user_error(prog, lambda: main(settings_from_args(settings_cls, sys.argv[1:], prog)))
