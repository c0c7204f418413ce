"""Obstacle tracks on the floor, in and out of view, from blobs placed where they stand."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from schemas.cues import Blob
from services.perception.geometry import Floor, Rigid
from services.perception.tracks import TrackConfig, Tracks, base_pixel
from services.vision.colour import DEFAULT_COLOURS, detect_blobs
from sim.core import SimCore
from sim.world import load_world
from tests.perception.test_geometry import CAMERA
from tests.sim.conftest import FakeClock


def _floor() -> Floor:
    floor = Floor.of(CAMERA)
    assert floor is not None
    return floor


FLOOR = _floor()
CONFIG = TrackConfig()


def _blob_at(point: np.ndarray) -> Blob:
    """An obstacle blob whose base (its lowest row's middle) shows ``point`` on the floor."""
    pixel = FLOOR.pixel(point)
    assert pixel is not None
    u, v = pixel
    return Blob(
        label="obstacle", center_px=(u, v - 5.0), area_px=100.0, bbox_px=(0, round(v) - 10, 1, 11)
    )


def test_a_crossing_mover_gets_its_velocity_and_is_predicted_out_of_view() -> None:
    tracks = Tracks(FLOOR, CONFIG)
    for k in range(6):  # 0.3 s apart, 0.7 m ahead, leaving to the right at 0.15 m/s
        tracks.saw([_blob_at(np.array([0.7, -0.35 - 0.045 * k]))], 0.3 * k)
    [(position, velocity)] = tracks.movers(1.5)
    assert velocity == pytest.approx([0.0, -0.15], abs=0.02)
    # Gone out of view to the right: still followed, where it should be by now …
    for k in range(6, 12):
        tracks.saw([], 0.3 * k)
    assert not FLOOR.in_view(np.array([0.7, -0.35 - 0.045 * 6]), CONFIG.view_margin_px)
    [(position, _)] = tracks.movers(3.3)
    assert position == pytest.approx([0.7, -0.35 - 0.15 * 3.3], abs=0.05)
    # … until it has been unseen too long.
    tracks.saw([], 0.3 * 11 + CONFIG.keep_s)
    assert tracks.movers(0.3 * 11 + CONFIG.keep_s) == []


def test_a_static_box_seen_while_the_robot_turns_is_no_mover_beside_a_mover() -> None:
    tracks = Tracks(FLOOR, CONFIG)
    box = np.array([0.8, 0.1])  # on the floor frame the robot starts in
    for k in range(8):
        back = tracks.pose.inverse()  # from the floor frame to where the robot sees it now
        mover = np.array([1.0, 0.5 - 0.045 * k])
        blobs = [_blob_at(back.apply(mover)), _blob_at(back.apply(box))]
        tracks.saw(blobs[:: 1 if k % 2 else -1], 0.3 * k)  # the vision's order is no order
        tracks.moved(Rigid(0.02, (0.004, 0.0)).scaled(2))  # a gentle left curve, 2 frames
    assert len(tracks.tracks) == 2
    speeds = sorted(np.linalg.norm(t.velocity) for t in tracks.tracks)
    assert speeds[0] < CONFIG.mover_m_s and speeds[1] == pytest.approx(0.15, abs=0.02)
    assert len(tracks.movers(2.4)) == 1


def test_a_track_predicted_in_view_but_not_seen_is_dropped() -> None:
    tracks = Tracks(FLOOR, CONFIG)
    for k in range(4):
        tracks.saw([_blob_at(np.array([0.8, 0.2 - 0.045 * k]))], 0.3 * k)
    assert len(tracks.movers(0.9)) == 1
    tracks.saw([], 1.2)  # it should be in the middle of the view
    assert len(tracks.movers(1.2)) == 1
    tracks.saw([], 1.5)
    assert tracks.movers(1.5) == []


def test_a_static_box_whose_base_row_wobbles_is_no_mover() -> None:
    tracks = Tracks(FLOOR, CONFIG)
    rng = np.random.default_rng(3)
    pixel = FLOOR.pixel(np.array([0.6, 0.1]))
    assert pixel is not None
    u, v = pixel
    for k in range(20):  # a pixel up or down at 0.6 m: 3.5 cm
        row = round(v) + int(rng.integers(-1, 2))
        box = (round(u) - 5, row - 10, 10, 11)
        tracks.saw(
            [Blob(label="obstacle", center_px=(u, row - 5), area_px=100, bbox_px=box)], 0.3 * k
        )
        assert tracks.movers(0.3 * k) == []
    assert len(tracks.tracks) == 1


def _sim_stamps(start_ticks: int, decisions: int) -> list[float]:
    """Decision stamps as the sim makes them: its clock sums 1/120 s ticks, an action (two
    frames) takes 36 of them, after ``start_ticks`` ticks of earlier episodes."""
    t = 0.0
    for _ in range(start_ticks):
        t += 1.0 / 120.0
    stamps = []
    for _ in range(decisions):
        for _ in range(36):
            t += 1.0 / 120.0
        stamps.append(t)
    return stamps


def test_tracks_do_not_depend_on_how_long_the_sim_ran_before() -> None:
    """A sighting exactly ``fit_s`` or ``keep_s`` old (a multiple of the action period) counts
    whatever the rounding of the stamps: the same episode after another one gave other
    decisions when it was left to the rounding."""

    def history(start_ticks: int) -> list[tuple[int, float]]:
        tracks, seen = Tracks(FLOOR, CONFIG), []
        stamps = _sim_stamps(start_ticks, 30)
        for k, t_s in enumerate(stamps):
            # A mover crossing to the left (its base wobbling), seen for 8 decisions.
            wobbly = np.array([0.8 + 0.02 * (-1) ** k, 0.2 + 0.045 * k])
            blobs = [_blob_at(wobbly)] if k < 8 else []
            tracks.saw(blobs, t_s)
            speed = float(np.linalg.norm(tracks.tracks[0].velocity)) if tracks.tracks else 0.0
            seen.append((len(tracks.tracks), round(speed, 9)))
        return seen

    first = history(0)
    assert first[7][1] == pytest.approx(0.15, abs=0.01)
    assert first[-1][0] == 0
    # Without the slack these starts (among 86 of 200 tried) fitted other sightings.
    for start in (7_976, 14_955, 122_631):
        assert history(start) == first, start


def test_a_rendered_box_is_placed_where_its_near_face_stands() -> None:
    core = SimCore(load_world("sketch"), seed=2, wall_clock_s=FakeClock())
    try:
        floor = Floor.of(core.description("mobile").camera)
        assert floor is not None
        core.world.place_obstacle("shuttle", (-2.25, 2.25), 0.0, 0.0)
        core.robots["mobile"].body.place((-1.0, 0.0), 0.0)
        lens_x = -1.0 + 0.125  # the lens is 12.5 cm ahead of the body's centre
        for ahead, left in ((0.5, 0.0), (0.7, 0.2), (0.9, -0.25)):
            core.world.place_obstacle("box", (lens_x + ahead, left), 0.0, 0.0)
            rgb = core.robots["mobile"].body.camera_image()
            hsv = cv2.cvtColor(rgb, cv2.COLOR_RGB2HSV)
            blobs = [b for b in detect_blobs(hsv, DEFAULT_COLOURS) if b.label == "obstacle"]
            assert len(blobs) == 1, (ahead, left)
            seen = floor.point(base_pixel(blobs[0]))
            assert seen is not None
            # The base row seen is the near face's (0.1 m before the box's centre) or a
            # near corner's, a few centimetres nearer still where the box is off to a side.
            assert seen[0] == pytest.approx(ahead - 0.1, abs=0.05), (ahead, left, seen)
            assert seen[1] == pytest.approx(left, abs=0.05), (ahead, left, seen)
    finally:
        core.close()
