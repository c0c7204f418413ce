"""What a brain core's handlers return: bus messages to send and learned models to store."""

from __future__ import annotations

from dataclasses import dataclass, field

from schemas.base import Message


@dataclass(frozen=True)
class Stored:
    """A learned model to save as the next version of ``model_name`` and announce."""

    model_name: str
    payload: bytes
    ext: str = "npz"
    metrics: dict[str, float] = field(default_factory=dict)


#: One output of a core's handler; a handler returns a list of them, sent in order.
Output = Message | Stored
