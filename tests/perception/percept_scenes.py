"""Cues of the mobile robot's 7×7 windows for percept and state tests."""

from __future__ import annotations

import numpy as np

from schemas.cues import Blob, TrackedTarget, VisionCues
from services.perception.percepts import PerceptConfig

CONFIG = PerceptConfig()

XS, YS = np.meshgrid(np.linspace(12, 148, 7), np.linspace(12, 108, 7))

CENTERS = np.stack([XS.ravel(), YS.ravel()], axis=1)


def cues_of(
    flow: np.ndarray | None = None,
    targets: list[TrackedTarget] | None = None,
    blobs: list[Blob] | None = None,
) -> VisionCues:
    """The mobile robot's cues of one frame: flow (zero unless given), tracked targets, blobs."""
    flow = np.zeros((49, 2)) if flow is None else flow
    return VisionCues(
        robot="mobile",
        frame_index=1,
        command_seq=1,
        last_of_command=True,
        blobs=blobs or [],
        flow_centers_px=CENTERS,
        flow_px=flow,
        compensated_flow_px=flow,
        targets=targets or [],
        latency_s=0.0,
    )


def target_seen(x: float, y: float, size: float) -> VisionCues:
    """The tracker on the target, and the target's smaller colour blob."""
    blob = Blob(label="target", center_px=(x, y), area_px=(0.6 * size) ** 2, bbox_px=(0, 0, 1, 1))
    tracked = TrackedTarget(label="target", lost=False, center_px=(x, y), size_px=size)
    return cues_of(targets=[tracked], blobs=[blob])
