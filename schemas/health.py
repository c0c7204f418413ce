"""A service's counters, answered by its health queryable; the doctor's delivery probe."""

from __future__ import annotations

from pydantic import Field

from schemas.base import Message


class ServiceHealth(Message):
    """Counters of one service process (contract 3: dropped messages are counted)."""

    service: str
    robot: str
    pid: int = Field(ge=0)
    uptime_s: float = Field(ge=0.0, description="Wall-clock seconds since start.")
    received: int = Field(ge=0)
    published: int = Field(ge=0)
    dropped_invalid: int = Field(ge=0)
    handler_errors: int = Field(default=0, ge=0)
    last_error: str = ""
    dropped_by_key: dict[str, int] = Field(default_factory=dict)


class DeliveryProbe(Message):
    """A message ``visuomotor doctor`` puts on one host's router to see it arrive on the others."""

    host: str = Field(description="The host whose router it was put on.")
    nonce: int = Field(ge=0, description="Tells this check's probes from an earlier one's.")
