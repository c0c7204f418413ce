"""The envelope every bus message shares: schema version, sequence number, sim-time stamp."""

from __future__ import annotations

from typing import Annotated, ClassVar

from pydantic import BaseModel, ConfigDict, Field, field_validator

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
    SCHEMA_VERSION: ClassVar[int] = 1

    schema_version: int = Field(default=1, description="Version of this message's schema.")
    seq: int = Field(default=0, ge=0, description="Per-publisher sequence number.")
    stamp_s: float = Field(default=0.0, ge=0.0, description="Sim time in seconds.")

    @field_validator("schema_version")
    @classmethod
    def _known_version(cls, version: int) -> int:
        if version != cls.SCHEMA_VERSION:
            raise ValueError(f"{cls.__name__} schema version {version} is not {cls.SCHEMA_VERSION}")
        return version


class Part(BaseModel):
    """A nested value inside a message (no envelope of its own)."""

    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)
