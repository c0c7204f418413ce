"""HSV blobs on synthetic discs: centres, absence, partial occlusion."""

from __future__ import annotations

import cv2
import numpy as np

from services.vision.colour import DEFAULT_COLOURS, detect_blobs

GREY = (110, 110, 110)
ORANGE = (255, 120, 0)
YELLOW = (230, 210, 0)
BLUE = (0, 60, 220)


def _disc(image: np.ndarray, center_px: tuple[float, float], radius_px: float, rgb) -> None:  # type: ignore[no-untyped-def]
    shift = 4  # sub-pixel centres: coordinates in 1/16 px
    centre = (round(center_px[0] * 16), round(center_px[1] * 16))
    cv2.circle(image, centre, round(radius_px * 16), rgb, -1, cv2.LINE_8, shift)


def _blobs(rgb: np.ndarray):  # type: ignore[no-untyped-def]
    return detect_blobs(cv2.cvtColor(rgb, cv2.COLOR_RGB2HSV), DEFAULT_COLOURS)


def test_disc_centres_within_one_pixel_and_absent_objects_absent() -> None:
    image = np.full((120, 160, 3), GREY, np.uint8)
    _disc(image, (52.3, 40.7), 9.0, ORANGE)
    _disc(image, (110.6, 80.2), 6.0, YELLOW)
    _disc(image, (130.1, 30.4), 5.0, YELLOW)
    blobs = _blobs(image)
    balls = [b for b in blobs if b.label == "ball"]
    knees = sorted((b for b in blobs if b.label == "knee"), key=lambda b: b.center_px[0])
    assert len(balls) == 1 and len(knees) == 2
    assert np.hypot(balls[0].center_px[0] - 52.3, balls[0].center_px[1] - 40.7) < 1.0
    assert np.hypot(knees[0].center_px[0] - 110.6, knees[0].center_px[1] - 80.2) < 1.0
    assert abs(balls[0].area_px - np.pi * 81) < 0.1 * np.pi * 81
    x, y, w, h = balls[0].bbox_px
    assert abs(w - 18) <= 2 and abs(h - 18) <= 2 and abs(x - 43) <= 1 and abs(y - 31) <= 1
    assert {b.label for b in blobs} == {"ball", "knee"}  # no pole, target or obstacle


def test_half_hidden_ball_is_still_found() -> None:
    image = np.full((120, 160, 3), GREY, np.uint8)
    _disc(image, (80.0, 60.0), 10.0, ORANGE)
    image[:, 80:] = BLUE  # a blue obstacle hides the right half of the ball
    blobs = _blobs(image)
    ball = next(b for b in blobs if b.label == "ball")
    assert abs(ball.area_px - np.pi * 50) < 0.15 * np.pi * 50
    assert ball.center_px[0] < 80 and abs(ball.center_px[1] - 60) < 1.0
    assert any(b.label == "target" for b in blobs)


def test_empty_scene_has_no_blobs() -> None:
    assert _blobs(np.full((120, 160, 3), GREY, np.uint8)) == []
