"""The sim's overview camera: a fixed pinhole view of the whole field from the side and above,
rendered with pybullet for videos of a run (no robot sees it)."""

from __future__ import annotations

import numpy as np
import pybullet as pb

EYE_M = (0.0, -1.35, 0.75)
"""Inside the field by its long side, above the robots' heads."""
TARGET_M = (0.0, 0.0, 0.12)
FOV_DEG = 60.0


class OverviewCamera:
    """Renders the field from :data:`EYE_M` towards :data:`TARGET_M`."""

    def __init__(self, width_px: int = 320, height_px: int = 240) -> None:
        self.width_px, self.height_px = width_px, height_px
        self._view = pb.computeViewMatrix(EYE_M, TARGET_M, (0.0, 0.0, 1.0))
        self._projection = pb.computeProjectionMatrixFOV(FOV_DEG, width_px / height_px, 0.05, 20.0)

    def render(self, client: int) -> np.ndarray:
        """H×W×3 uint8 RGB image of the field now."""
        _, _, rgba, _, _ = pb.getCameraImage(
            self.width_px,
            self.height_px,
            self._view,
            self._projection,
            renderer=pb.ER_TINY_RENDERER,
            flags=pb.ER_NO_SEGMENTATION_MASK,
            shadow=0,
            physicsClientId=client,
        )
        image = np.asarray(rgba, dtype=np.uint8).reshape(self.height_px, self.width_px, 4)
        return np.ascontiguousarray(image[:, :, :3])
