"""What a robot's vision extracts from one camera frame."""

from __future__ import annotations

from typing import Annotated

import numpy as np
from pydantic import Field, model_validator

from schemas.base import Message, Name, Part
from schemas.ndarray import Array, check_named_dims

#: N×2 pixel vectors, one row per flow window; NaN rows mark an ambiguous match.
_FlowRows = Annotated[np.ndarray, Array(("N", 2), allow_nan=True)]


class Blob(Part):
    """A coloured region: ball, the partner's knees, a pole, a target or an obstacle."""

    label: str
    center_px: tuple[float, float] = Field(description="(x, y) image pixels.")
    area_px: float = Field(ge=0.0)
    bbox_px: tuple[int, int, int, int] = Field(description="(x, y, width, height) pixels.")
    flow_px: tuple[float, float] | None = Field(
        default=None, description="Centre's motion (dx, dy) since the previous frame, if seen."
    )
    compensated_flow_px: tuple[float, float] | None = Field(
        default=None, description="flow_px minus the static-environment flow at the centre."
    )


class TrackedTarget(Part):
    """The five-window tracker's estimate (motion sketch §4.2)."""

    label: str
    lost: bool
    center_px: tuple[float, float] = (0.0, 0.0)
    size_px: float = Field(default=0.0, ge=0.0)
    resolution_level: int = Field(default=0, ge=0, le=2, description="0: full, 1: 1/2, 2: 1/4.")


class VisionCues(Message):
    """Cues of one frame, stamped with that frame's time and command."""

    robot: Name
    frame_index: int = Field(ge=0)
    command_seq: int = Field(ge=0)
    last_of_command: bool = False
    blobs: list[Blob] = Field(default_factory=list)
    flow_centers_px: Annotated[np.ndarray, Array(("N", 2))] = Field(
        description="N×2 window centres (x, y) in pixels."
    )
    flow_px: _FlowRows = Field(
        description="N×2 block-matching flow since the previous frame (NaN: ambiguous)."
    )
    compensated_flow_px: _FlowRows = Field(
        description="N×2 flow minus the static-environment flow of the running primitive."
    )
    flow_texture_px: Annotated[np.ndarray, Array(("N",), may_be_empty=True)] = Field(
        default_factory=lambda: np.zeros(0),
        description="N grey-level standard deviation of each flow window's block in the frame "
        "it was matched from (0: a flat surface); empty when not measured.",
    )
    targets: list[TrackedTarget] = Field(default_factory=list)
    latency_s: float = Field(ge=0.0, description="Wall-clock processing time of this frame.")

    @model_validator(mode="after")
    def _one_row_per_window(self) -> VisionCues:
        check_named_dims(self)
        return self

    def blob(self, label: str) -> Blob | None:
        """The largest blob with ``label``, if seen."""
        found = [b for b in self.blobs if b.label == label]
        return max(found, key=lambda b: b.area_px) if found else None
