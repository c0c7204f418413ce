"""What a robot senses: its camera and its proprioception."""

from __future__ import annotations

import numpy as np
from pydantic import Field, field_validator

from schemas.base import Message, Name
from schemas.ndarray import NDArray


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
    image: NDArray = Field(description="H×W×3 uint8 RGB image.")

    @field_validator("image")
    @classmethod
    def _rgb_uint8(cls, image: np.ndarray) -> np.ndarray:
        if image.dtype != np.uint8 or image.ndim != 3 or image.shape[2] != 3:
            raise ValueError(f"image must be H×W×3 uint8, got {image.dtype} {image.shape}")
        if image.shape[0] < 8 or image.shape[1] < 8:
            raise ValueError(f"image of {image.shape[:2]} pixels is too small")
        return image


class Proprioception(Message):
    """Joint state, foot force sensors and the body's tilt (what an IMU and encoders give)."""

    robot: Name
    command_seq: int = Field(ge=0)
    joint_angles_rad: NDArray = Field(description="One angle per actuated joint, spec order.")
    joint_velocities_rad_s: NDArray = Field(description="One velocity per actuated joint.")
    foot_forces_n: NDArray = Field(
        description="feet × sensors normal forces (humanoids: 2×4, left foot first); 0×4 if none."
    )
    cop_in_foot_m: NDArray = Field(
        description="feet × 2 centre of pressure (x forward, y left) in each foot's frame."
    )
    torso_roll_rad: float = 0.0
    torso_pitch_rad: float = 0.0

    @field_validator("joint_angles_rad", "joint_velocities_rad_s")
    @classmethod
    def _vector(cls, values: np.ndarray) -> np.ndarray:
        if values.ndim != 1 or not np.isfinite(values).all():
            raise ValueError("joint vectors must be 1-D and finite")
        return values
