"""A brain's guard against a repeated request.

The experimenter sends a step's request again when no command answered it in time (right
after the router came back a request can be lost); a brain that did get the first copy must
not start the step over, so a request equal to the one before it is dropped.
"""

from __future__ import annotations


class Repeats:
    """Remembers the last request's identity."""

    def __init__(self) -> None:
        self._last: tuple[object, ...] | None = None

    def fresh(self, *identity: object) -> bool:
        """False when ``identity`` is the previous request's (a copy sent again)."""
        if identity == self._last:
            return False
        self._last = identity
        return True
