"""The five-window tracker: occlusion, scale change with a resolution switch, re-finding."""

from __future__ import annotations

import numpy as np

from services.vision.tracker import FiveWindowTracker
from tests.vision.vision_scenes import paste, texture


def _scene(rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    background = texture(rng, 120, 160, blur_px=2.0) // 2 + 64
    target = texture(rng, 64, 64, blur_px=2.5)
    return background, target


def test_follows_a_moving_target_with_two_windows_occluded(rng: np.random.Generator) -> None:
    background, target = _scene(rng)
    tracker = FiveWindowTracker("target")
    center = np.array([60.0, 60.0])
    tracker.start(paste(background, target, tuple(center), 28), tuple(center), 28)
    for _ in range(12):
        center += (2.0, 1.0)
        frame = paste(background, target, tuple(center), 28)
        # A static grey occluder over the two left windows of the target.
        x, y = int(center[0]), int(center[1])
        frame[y - 14 : y + 14, x - 14 : x - 2] = 90
        found = tracker.update(frame)
    assert not found.lost
    assert np.linalg.norm(np.array(found.center_px) - center) < 2.0


def test_scale_doubling_switches_resolution(rng: np.random.Generator) -> None:
    background, target = _scene(rng)
    tracker = FiveWindowTracker("target")
    center = (80.0, 60.0)
    tracker.start(paste(background, target, center, 22), center, 22)
    assert tracker.report().resolution_level == 0
    for size in np.geomspace(22, 48, 16)[1:]:
        found = tracker.update(paste(background, target, center, round(size)))
    assert not found.lost
    assert found.resolution_level == 1
    assert abs(found.size_px - 48) < 0.15 * 48
    assert np.linalg.norm(np.array(found.center_px) - center) < 2.5


def test_refinds_a_target_that_left_and_came_back(rng: np.random.Generator) -> None:
    background, target = _scene(rng)
    tracker = FiveWindowTracker("target")
    tracker.start(paste(background, target, (120.0, 60.0), 24), (120.0, 60.0), 24)
    for x in (128.0, 136.0, 146.0, 158.0, 175.0, 200.0):
        found = tracker.update(paste(background, target, (x, 60.0), 24))
    assert found.lost
    back = (40.0, 80.0)
    found = tracker.update(paste(background, target, back, 24))
    assert not found.lost
    assert np.linalg.norm(np.array(found.center_px) - back) < 2.0
    assert abs(found.size_px - 24) < 5
