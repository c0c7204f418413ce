"""What a robot senses: its camera and its proprioception."""

from __future__ import annotations

from typing import Annotated

import numpy as np
from pydantic import Field, field_validator, model_validator

from schemas.base import Message, Name
from schemas.ndarray import Array, check_named_dims

#: The smallest frame a camera may send, per side.
MIN_IMAGE_SIDE_PX = 8


class CameraImage(Message):
    """One frame of a robot's camera, already warped to the robot's lens."""

    robot: Name
    frame_index: int = Field(ge=0, description="Frames published by this camera so far.")
    command_seq: int = Field(ge=0, description="seq of the command running at capture.")
    last_of_command: bool = Field(
        default=False, description="True for the last frame of the finished primitive."
    )
    placed: bool = Field(
        default=False,
        description="True for the first frame after the robot was placed or the world reset: "
        "the view jumped, so nothing in it follows from the frame before.",
    )
    lens_id: str = Field(description="Lens model of the camera (see the robot description).")
    image: Annotated[np.ndarray, Array(("H", "W", 3), dtypes=("|u1",))] = Field(
        description="H×W×3 uint8 RGB image."
    )

    @field_validator("image")
    @classmethod
    def _large_enough(cls, image: np.ndarray) -> np.ndarray:
        if min(image.shape[:2]) < MIN_IMAGE_SIDE_PX:
            raise ValueError(f"image of {image.shape[:2]} pixels is too small")
        return image


class Proprioception(Message):
    """Joint state, foot force sensors and the body's tilt (what an IMU and encoders give)."""

    robot: Name
    command_seq: int = Field(ge=0)
    joint_angles_rad: Annotated[np.ndarray, Array(("J",))] = Field(
        description="One angle per actuated joint, spec order."
    )
    joint_velocities_rad_s: Annotated[np.ndarray, Array(("J",))] = Field(
        description="One velocity per actuated joint."
    )
    foot_forces_n: Annotated[np.ndarray, Array(("F", 4))] = Field(
        description="feet × 4 sensors normal forces (humanoids: 2×4, left foot first); 0×4 if none."
    )
    cop_in_foot_m: Annotated[np.ndarray, Array(("F", 2))] = Field(
        description="feet × 2 centre of pressure (x forward, y left) in each foot's frame."
    )
    torso_roll_rad: float = 0.0
    torso_pitch_rad: float = 0.0

    @model_validator(mode="after")
    def _one_value_per_joint_and_foot(self) -> Proprioception:
        check_named_dims(self)
        return self
