"""Ground truth for metrics and tests. No brain subscribes to these (contract 1)."""

from __future__ import annotations

from typing import Annotated

import numpy as np
from pydantic import Field

from schemas.base import Message, Part
from schemas.ndarray import Array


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


class OverviewImage(Message):
    """A frame of the sim's overview camera (a view of the whole field, for videos); no robot
    sees it."""

    frame_index: int = Field(ge=0, description="Overview frames published so far.")
    image: Annotated[np.ndarray, Array(("H", "W", 3), dtypes=("|u1",))] = Field(
        description="H×W×3 uint8 RGB image."
    )


class RefereeEvent(Message):
    """Something the referee saw: a fall, a reset, a touch, a collision, a pass."""

    kind: str
    robot: str = ""
    detail: str = ""
    value: float = 0.0
