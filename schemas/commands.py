"""Commands to a body, their status, the sim clock, the robot description and fixtures."""

from __future__ import annotations

import math
from typing import Literal

from pydantic import Field, field_validator, model_validator

from schemas.base import Message, Name, Part


class PrimitiveCommand(Message):
    """Run one primitive (a step, a kick, a trap, a wheel action) with its parameters.

    ``seq`` is the command's id: the status and every frame recorded while it runs carry it.
    """

    robot: Name
    primitive: Name
    params: dict[str, float] = Field(default_factory=dict, description="Parameter by name.")


PrimitiveState = Literal["queued", "running", "done", "refused", "timeout", "fallen"]


class PrimitiveStatus(Message):
    """What happened to a command; ``done`` frees the robot's brain to decide the next one."""

    robot: Name
    command_seq: int = Field(ge=0)
    primitive: str
    state: PrimitiveState
    reason: str = Field(default="", description="Why a command was refused or stopped.")
    duration_s: float = Field(default=0.0, ge=0.0)
    last_frame_index: int | None = Field(
        default=None, description="frame_index of the last camera frame of this command."
    )


class ParamSpec(Part):
    """One continuous parameter of a primitive, with its range and meaning."""

    name: Name
    min: float
    max: float
    unit: str
    meaning: str

    @model_validator(mode="after")
    def _ordered(self) -> ParamSpec:
        if not self.min <= self.max:
            raise ValueError(f"parameter {self.name}: min {self.min} > max {self.max}")
        return self

    def refuse(self, value: float) -> str | None:
        """Say why ``value`` cannot be executed, or None when it can."""
        if not math.isfinite(value):
            return f"{self.name}={value} is not finite"
        if not self.min <= value <= self.max:
            return f"{self.name}={value} outside [{self.min}, {self.max}] {self.unit}"
        return None


class PrimitiveSpec(Part):
    """A primitive a body offers: its module and parameters."""

    name: Name
    module: str = Field(description="approach, kick, trap, idle or drive.")
    meaning: str = ""
    params: list[ParamSpec] = Field(default_factory=list)

    def refuse(self, params: dict[str, float]) -> str | None:
        """Say why ``params`` cannot be executed by this primitive, or None when they can."""
        names = {p.name for p in self.params}
        unknown = sorted(set(params) - names)
        if unknown:
            return f"{self.name} has no parameter {', '.join(unknown)}"
        missing = sorted(names - set(params))
        if missing:
            return f"{self.name} needs parameter {', '.join(missing)}"
        for spec in self.params:
            reason = spec.refuse(params[spec.name])
            if reason:
                return f"{self.name}: {reason}"
        return None


class CameraInfo(Part):
    """What a brain may know of its own camera."""

    width_px: int = Field(gt=0)
    height_px: int = Field(gt=0)
    lens_id: str
    fov_deg: float = Field(gt=0.0)
    period_s: float = Field(gt=0.0)
    pitch_rad: float = Field(default=0.0, description="How far it looks down from level.")
    eye_height_m: float = Field(
        default=0.0, ge=0.0, description="The lens above the floor at rest (0: not known)."
    )


class RobotDescription(Message):
    """A body as its brain learns it from the bus (answered by the sim's queryable)."""

    robot: Name
    spec_name: str
    body_kind: Literal["humanoid", "mobile"]
    joint_count: int = Field(ge=0)
    height_m: float = Field(gt=0.0)
    camera: CameraInfo
    primitives: list[PrimitiveSpec]

    def primitive(self, name: str) -> PrimitiveSpec | None:
        """The primitive called ``name``, if the body has one."""
        return next((p for p in self.primitives if p.name == name), None)

    def refuse(self, command: PrimitiveCommand) -> str | None:
        """Say why the body cannot execute ``command``, or None when it can."""
        spec = self.primitive(command.primitive)
        if spec is None:
            return f"unknown primitive {command.primitive!r} for {self.robot}"
        return spec.refuse(command.params)


class SimClock(Message):
    """The sim's time, published every control tick it advances."""

    step: int = Field(ge=0, description="Physics steps since start.")
    running_robots: list[str] = Field(default_factory=list)
    waiting_robots: list[str] = Field(default_factory=list)


FixtureAction = Literal[
    "place_ball",
    "roll_ball",
    "place_robot",
    "place_obstacle",
    "reset",
    "gate_robot",
    "release_robot",
    "ungate_robot",
]


class SimFixture(Message):
    """An experimenter's hand in the world (orchestrator only; no brain publishes it)."""

    action: FixtureAction
    target: str = Field(default="", description="Robot or obstacle name, when it matters.")
    x_m: float = 0.0
    y_m: float = 0.0
    yaw_rad: float = 0.0
    speed_m_s: float = Field(default=0.0, ge=0.0, le=5.0)
    heading_rad: float = 0.0


class FixtureAck(Message):
    """The sim's answer to a fixture, so the orchestrator knows the world is set."""

    fixture_seq: int = Field(ge=0)
    ok: bool
    reason: str = ""

    @field_validator("reason")
    @classmethod
    def _short(cls, reason: str) -> str:
        return reason[:500]
