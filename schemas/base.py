"""The envelope every bus message shares: schema version, sequence number, sim-time stamp."""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import BaseModel, ConfigDict, Field

#: A robot, world or service name: one key-expression chunk, no wildcards or separators.
Name = Annotated[str, Field(min_length=1, max_length=64, pattern=r"^[A-Za-z0-9_\-.]+$")]


class Message(BaseModel):
    """Base of every message on the bus.

    ``seq`` counts messages per publisher and key; ``stamp_s`` is sim time (never the wall
    clock), so a recorded run replays identically. Floats refuse NaN and infinity unless a
    field is an array (flow vectors use NaN to mark an ambiguous window).
    """

    model_config = ConfigDict(
        extra="forbid", frozen=True, allow_inf_nan=False, arbitrary_types_allowed=True
    )

    schema_version: Literal[1] = Field(
        default=1,
        description="Version of this message's schema; a subclass that changes "
        "its fields narrows this to its new version.",
    )
    seq: int = Field(default=0, ge=0, description="Per-publisher sequence number.")
    stamp_s: float = Field(default=0.0, ge=0.0, description="Sim time in seconds.")


class Part(BaseModel):
    """A nested value inside a message (no envelope of its own)."""

    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)
