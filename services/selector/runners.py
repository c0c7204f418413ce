"""The selector's module runners, by the modules each serves: the one list the service, its
settings and the structural tests read (a new runner is one file and one line here)."""

from __future__ import annotations

from typing import Any

from schemas.modules import Module
from services.runtime.model_follow import Codecs
from services.selector.core import ApproachSelector
from services.selector.kick import KickSelector
from services.selector.module import ModuleRunner
from services.selector.search import SearchSelector
from services.selector.trap import TrapSelector

RUNNERS: tuple[type[ModuleRunner[Any]], ...] = (
    ApproachSelector,
    KickSelector,
    TrapSelector,
    SearchSelector,
)


def runner_of(module: Module) -> type[ModuleRunner[Any]]:
    """The runner that serves ``module``; KeyError when none does."""
    found = [runner for runner in RUNNERS if module in runner.modules]
    if len(found) != 1:
        raise KeyError(f"{len(found)} runners serve {module}")
    return found[0]


def followed_models() -> Codecs:
    """Every model some runner follows, with its codec."""
    return {name: codec for runner in RUNNERS for name, codec in runner.follows.items()}
