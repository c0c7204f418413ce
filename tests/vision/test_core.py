"""VisionCore: cues per frame, self-motion compensation, bad frames refused and counted."""

from __future__ import annotations

import itertools

import cv2
import numpy as np
import pytest

from schemas.commands import PrimitiveStatus
from schemas.cues import VisionCues
from services.vision.core import FrameError, VisionCore
from tests.vision.vision_scenes import camera_frame, robot_description, texture, textured_scene


def test_cues_flow_and_compensation(rng: np.random.Generator) -> None:
    ticks = itertools.count()
    core = VisionCore(robot_description(), clock=lambda: 0.25 * next(ticks))
    state = rng.bit_generator.state
    first = core.cues(camera_frame(textured_scene(rng, 0, 0, (60, 50)), 0))
    assert first.flow_px.shape == (49, 2) and np.isnan(first.flow_px).all()
    assert first.latency_s == pytest.approx(0.25)
    rng.bit_generator.state = state  # same texture, moved by (3, -2); the ball by (10, 0)
    core.on_status(PrimitiveStatus(robot="r1", command_seq=4, primitive="turn", state="running"))
    core.set_static_flow("turn", np.tile([3.0, -2.0], (49, 1)))
    cues = core.cues(camera_frame(textured_scene(rng, 3, -2, (70, 50)), 1, command_seq=4))
    assert cues.stamp_s == pytest.approx(0.1) and cues.frame_index == 1 and cues.command_seq == 4
    finite = np.isfinite(cues.flow_px[:, 0])
    assert finite.sum() > 40
    assert np.abs(np.nanmedian(cues.flow_px, axis=0) - [3, -2]).max() < 0.3
    assert np.abs(np.nanmedian(cues.compensated_flow_px, axis=0)).max() < 0.3
    ball = cues.blob("ball")
    assert ball is not None
    assert ball.flow_px == pytest.approx((10.0, 0.0), abs=0.5)
    assert ball.compensated_flow_px == pytest.approx((7.0, 2.0), abs=0.5)


def test_humanoid_has_24_windows_and_raw_flow_without_static(rng: np.random.Generator) -> None:
    core = VisionCore(robot_description("humanoid"))
    state = rng.bit_generator.state
    core.cues(camera_frame(textured_scene(rng, 0, 0, (60, 50)), 0))
    rng.bit_generator.state = state
    cues = core.cues(camera_frame(textured_scene(rng, -4, 1, (60, 50)), 1))
    assert cues.flow_centers_px.shape == (24, 2)
    np.testing.assert_array_equal(cues.compensated_flow_px, cues.flow_px)


def test_windows_scale_with_resolution() -> None:
    core = VisionCore(robot_description(width_px=320, height_px=240))
    assert (core.window_px, core.search_px) == (16, 32)


def test_target_is_tracked_from_its_blob(rng: np.random.Generator) -> None:
    core = VisionCore(robot_description())
    for index, x in enumerate((50, 54, 58)):
        rgb = np.repeat(texture(rng, 120, 160)[:, :, None], 3, 2)
        rgb[40:60, x - 10 : x + 10] = (0, 60, 220)
        cues = core.cues(camera_frame(np.ascontiguousarray(rgb), index))
    (target,) = cues.targets
    assert not target.lost
    assert target.center_px == pytest.approx((58 - 0.5, 49.5), abs=1.5)


def test_tracker_off_the_target_restarts_from_its_blob(rng: np.random.Generator) -> None:
    """A tracker that follows something of the target's grey but not its colour while the
    target's blob is elsewhere in view is restarted on the blob (after stage 1 it had locked
    onto the floor's texture and never let go)."""
    core = VisionCore(robot_description())
    floor = np.repeat(texture(rng, 120, 160)[:, :, None], 3, 2)
    shade = 0.6 + 0.4 * texture(rng, 20, 20)[:, :, None] / 255.0
    patch = (shade * np.array([0, 60, 220])).astype(np.uint8)  # a textured target
    rgb = floor.copy()
    rgb[40:60, 40:60] = patch
    core.cues(camera_frame(np.ascontiguousarray(rgb), 0))
    rgb = floor.copy()
    # The template's look without the colour: the tracker follows it, there is no blob.
    rgb[40:60, 40:60] = cv2.cvtColor(patch, cv2.COLOR_RGB2GRAY)[:, :, None]
    cues = core.cues(camera_frame(np.ascontiguousarray(rgb), 1))
    assert [t.lost for t in cues.targets] == [False]
    rgb[70:90, 120:140] = (0, 60, 220)  # the target itself, far from what the tracker follows
    cues = core.cues(camera_frame(np.ascontiguousarray(rgb), 2))
    (target,) = cues.targets
    assert not target.lost
    assert target.center_px == pytest.approx((129.5, 79.5), abs=2.0)


def test_no_tracker_report_off_a_target_cut_by_the_frame_edge(rng: np.random.Generator) -> None:
    """With the target's blob at the edge of the view (too cut to restart the tracker on),
    the tracker following something else is not reported: the blob is the sighting."""
    core = VisionCore(robot_description())
    floor = np.repeat(texture(rng, 120, 160)[:, :, None], 3, 2)
    shade = 0.6 + 0.4 * texture(rng, 20, 20)[:, :, None] / 255.0
    patch = (shade * np.array([0, 60, 220])).astype(np.uint8)
    rgb = floor.copy()
    rgb[40:60, 40:60] = patch
    core.cues(camera_frame(np.ascontiguousarray(rgb), 0))
    rgb = floor.copy()
    rgb[40:60, 40:60] = cv2.cvtColor(patch, cv2.COLOR_RGB2GRAY)[:, :, None]  # followed, no blob
    core.cues(camera_frame(np.ascontiguousarray(rgb), 1))
    rgb[70:90, 154:160] = (0, 60, 220)  # the target, cut by the right edge
    cues = core.cues(camera_frame(np.ascontiguousarray(rgb), 2))
    blob = cues.blob("target")
    assert blob is not None and blob.center_px[0] > 150
    assert cues.targets == []


def test_a_placement_starts_vision_afresh(rng: np.random.Generator) -> None:
    """After a frame flagged ``placed`` the cues are those of a vision that never saw the
    frames before it: no flow against the last frame of the previous episode, no tracker
    carried over (an episode's outcome depended on the one before it)."""

    def scene(dx: int, target_x: int) -> np.ndarray:
        rgb = textured_scene(rng, dx, 0, (60, 90))
        rgb[30:50, target_x : target_x + 20] = (0, 60, 220)
        return rgb

    before = [scene(dx, 40 + 3 * dx) for dx in (0, 2, 4)]
    after = [scene(dx, 100 + 3 * dx) for dx in (0, 3)]

    def cues(frames: list[np.ndarray], placed_at: int | None) -> list[VisionCues]:
        core = VisionCore(robot_description(), clock=lambda: 0.0)
        return [
            core.cues(camera_frame(rgb, i, placed=i == placed_at)) for i, rgb in enumerate(frames)
        ]

    def comparable(c: VisionCues) -> dict[str, object]:
        return c.model_dump(exclude={"seq", "frame_index", "stamp_s"})

    fresh = cues(after, None)
    placed = cues(before + after, len(before))[len(before) :]
    carried = cues(before + after, None)[len(before) :]
    assert np.isnan(placed[0].flow_px).all()
    for got, want in zip(placed, fresh, strict=True):
        np.testing.assert_equal(comparable(got), comparable(want))
    assert np.isfinite(carried[0].flow_px).any()  # unflagged, it matched the frame before


def test_bad_frames_are_refused_and_counted(rng: np.random.Generator) -> None:
    core = VisionCore(robot_description())
    good = textured_scene(rng, 0, 0, (60, 50))
    bad = {
        "wrong_size": np.zeros((100, 160, 3), np.uint8),
        "wrong_dtype": np.zeros((120, 160, 3), np.uint16),
        "empty": np.zeros((0, 0, 3), np.uint8),
    }
    for reason, pixels in bad.items():
        frame = camera_frame(good, 0).model_copy(update={"image": pixels})
        with pytest.raises(FrameError, match=reason):
            core.cues(frame)
    other = camera_frame(good, 0).model_copy(update={"robot": "r2"})
    with pytest.raises(FrameError):
        core.cues(other)
    assert core.refused == {"wrong_size": 1, "wrong_dtype": 1, "empty": 1, "wrong_robot": 1}
    assert core.cues(camera_frame(good, 1)).frame_index == 1
    with pytest.raises(ValueError):
        core.set_static_flow("walk", np.zeros((24, 2)))
