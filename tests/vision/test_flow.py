"""Block-matching flow on synthetic pairs with known motion."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from services.vision.flow import block_matching_flow, grid_centers, match_blocks, window_texture
from tests.vision.vision_scenes import texture

CENTERS = grid_centers(160, 120, 7, 7, 12)


def _warp(
    image: np.ndarray, dx: float, dy: float, angle_deg: float
) -> tuple[np.ndarray, np.ndarray]:
    """``image`` moved by (dx, dy) and rotated about the frame centre, and the affine used."""
    centre = (image.shape[1] / 2.0, image.shape[0] / 2.0)
    affine: np.ndarray = cv2.getRotationMatrix2D(centre, angle_deg, 1.0)
    affine[:, 2] += (dx, dy)
    return cv2.warpAffine(image, affine, image.shape[::-1], flags=cv2.INTER_LINEAR), affine


@pytest.mark.parametrize("subpixel", [False, True])
def test_known_translations_rotations_and_noise(rng: np.random.Generator, subpixel: bool) -> None:
    per_pair: list[np.ndarray] = []
    for _ in range(12):
        prev = texture(rng, 120, 160)
        dx, dy = rng.uniform(-7, 7, 2)
        curr, affine = _warp(prev, dx, dy, rng.uniform(-2, 2))
        noisy = np.clip(curr + rng.normal(0, 3, curr.shape), 0, 255).astype(np.uint8)
        truth = CENTERS @ affine[:, :2].T + affine[:, 2] - CENTERS
        flow = block_matching_flow(prev, noisy, CENTERS, subpixel=subpixel)
        per_pair.append(np.linalg.norm(flow - truth, axis=1))
    errors = np.concatenate(per_pair)
    assert np.isfinite(errors).mean() > 0.9
    assert np.nanmedian(errors) < (0.25 if subpixel else 0.5)


def test_integer_shift_is_exact_in_both_signs(rng: np.random.Generator) -> None:
    scene = texture(rng, 150, 190)
    prev = scene[15:135, 15:175]
    for dx, dy in [(7, -7), (-7, 7), (-8, 0), (0, 3)]:
        curr = scene[15 - dy : 135 - dy, 15 - dx : 175 - dx]
        flow = block_matching_flow(prev, curr, CENTERS)
        np.testing.assert_array_equal(flow, np.tile([dx, dy], (len(CENTERS), 1)))


def test_flat_windows_are_nan_and_textured_ones_are_not(rng: np.random.Generator) -> None:
    prev = texture(rng, 120, 160)
    prev[:, :80] = 120  # left half flat
    curr = np.roll(prev, (2, 3), axis=(0, 1))
    noise = rng.normal(0, 1.5, prev.shape)
    curr = np.clip(curr + noise, 0, 255).astype(np.uint8)
    flow = block_matching_flow(prev, curr, CENTERS)
    flat = CENTERS[:, 0] + 12 < 80  # window and its search area in the flat half
    textured = CENTERS[:, 0] - 12 > 83
    assert np.isnan(flow[flat]).all()
    np.testing.assert_array_equal(flow[textured], np.tile([3, 2], (textured.sum(), 1)))


def test_window_texture_tells_a_flat_face_from_texture(rng: np.random.Generator) -> None:
    frame = texture(rng, 120, 160)
    frame[:, :80] = 120  # a flat face on the left
    frame[:, 78:80] = 250  # its bright edge, right of the flat windows' blocks
    texture_px = window_texture(frame, CENTERS, window=8)
    flat = CENTERS[:, 0] + 4 <= 78
    textured = CENTERS[:, 0] - 4 >= 80
    assert flat.any() and textured.any()
    np.testing.assert_array_equal(texture_px[flat], 0.0)
    assert texture_px[textured].min() > 5.0
    block = frame[56:64, 116:124].astype(float)  # the window centred on (120, 60), exactly
    at = window_texture(frame, np.array([[120.0, 60.0]]), window=8)
    assert at[0] == pytest.approx(block.std(), rel=1e-4)
    with pytest.raises(ValueError, match="grayscale"):
        window_texture(np.zeros((4, 4, 3), np.uint8), CENTERS)


def test_edge_of_frame_candidates_are_ignored(rng: np.random.Generator) -> None:
    scene = texture(rng, 120, 160)
    centers = np.array([[4.0, 4.0], [154.0, 114.0]])
    curr = np.roll(scene, (1, 2), axis=(0, 1))
    flow = block_matching_flow(scene, curr, centers)
    np.testing.assert_array_equal(flow, [[2, 1], [2, 1]])


def test_other_sizes_and_quality(rng: np.random.Generator) -> None:
    scene = texture(rng, 240, 320, blur_px=2.0)
    prev, curr = scene[20:220, 20:300], scene[25:225, 11:291]
    centers = grid_centers(280, 200, 5, 4, 30)
    match = match_blocks(prev, curr, centers, window=16, search=32)
    np.testing.assert_array_equal(match.flow_px, np.tile([9, -5], (20, 1)))
    assert (match.best_sad_per_px == 0).all() and (match.contrast_per_px > 2).all()


@pytest.mark.parametrize(
    ("prev", "curr", "centers"),
    [
        (np.zeros((120, 160), np.float32), np.zeros((120, 160), np.uint8), CENTERS),
        (np.zeros((120, 160, 3), np.uint8), np.zeros((120, 160, 3), np.uint8), CENTERS),
        (np.zeros((120, 160), np.uint8), np.zeros((100, 160), np.uint8), CENTERS),
        (np.zeros((0, 0), np.uint8), np.zeros((0, 0), np.uint8), CENTERS),
        (np.zeros((120, 160), np.uint8), np.zeros((120, 160), np.uint8), [[1.0, 60.0]]),
        (np.zeros((120, 160), np.uint8), np.zeros((120, 160), np.uint8), [[np.nan, 60.0]]),
    ],
)
def test_bad_input_is_refused(prev: np.ndarray, curr: np.ndarray, centers: object) -> None:
    with pytest.raises(ValueError):
        block_matching_flow(prev, curr, np.asarray(centers))
