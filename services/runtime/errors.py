"""One line for a mistake a user can fix, in place of a traceback (CLI and service start-up)."""

from __future__ import annotations

import os
import sys
from collections.abc import Callable

DEBUG_ENV = "VM_DEBUG"
"""Set it to get the full traceback of a user error too."""


class UserError(Exception):
    """A mistake in what the user asked for; the message says what is wrong and how to fix it."""


def user_message(exc: BaseException) -> str | None:
    """The one-line message for an error a user can fix; None for a bug (keep its traceback)."""
    if os.environ.get(DEBUG_ENV):
        return None
    files = FileNotFoundError | FileExistsError | IsADirectoryError | NotADirectoryError
    if isinstance(exc, UserError | ValueError | TimeoutError | KeyError | files | PermissionError):
        if type(exc).__name__ == "ValidationError":
            return _validation(exc)
        text = str(exc.args[0]) if isinstance(exc, KeyError) and exc.args else str(exc)
        return " ".join(text.split())
    if type(exc).__module__.startswith("zenoh"):
        return f"zenoh: {' '.join(str(exc).split())} (is the router running? `visuomotor up`)"
    return None


def _validation(exc: BaseException) -> str:
    """A pydantic ValidationError as its first problem, and how many there are."""
    errors = exc.errors()  # type: ignore[attr-defined]
    first = errors[0]
    where = ".".join(str(part) for part in first["loc"]) or "value"
    more = f" (and {len(errors) - 1} more)" if len(errors) > 1 else ""
    title = getattr(exc, "title", "settings")
    return f"{title}: {where}: {first['msg']}{more}"


def exit_on_user_error(prog: str, call: Callable[[], object]) -> None:
    """Run ``call``; a user's mistake in it prints ``prog: message`` and exits with code 2."""
    try:
        call()
    except Exception as exc:
        message = user_message(exc)
        if message is None:
            raise
        print(f"{prog}: {message}", file=sys.stderr)
        raise SystemExit(2) from None
