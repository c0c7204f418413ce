"""Ground truth for metrics and tests. No brain subscribes to these (contract 1)."""

from __future__ import annotations

from pydantic import Field

from schemas.base import Message, Part


class BodyPose(Part):
    """A body's pose in the world frame."""

    name: str
    x_m: float
    y_m: float
    z_m: float
    yaw_rad: float
    tilt_rad: float = 0.0


class RefereeState(Message):
    """Poses of every robot, the ball and the obstacles."""

    bodies: list[BodyPose] = Field(default_factory=list)
    ball_velocity_m_s: tuple[float, float] = (0.0, 0.0)


class RefereeEvent(Message):
    """Something the referee saw: a fall, a reset, a touch, a collision, a pass."""

    kind: str
    robot: str = ""
    detail: str = ""
    value: float = 0.0
