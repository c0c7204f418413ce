"""Lens models: a known 3-D point lands where the model says; fish-eye sees more than semi."""

from __future__ import annotations

import math

import numpy as np
import pybullet as pb
import pytest

from sim.body import Camera
from sim.lens import Lens
from sim.spec import CameraSpec

MODELS = ["pinhole", "equidistant", "stereographic"]


@pytest.mark.parametrize("model", MODELS)
def test_rays_and_project_agree(model: str) -> None:
    lens = Lens(model, 100.0, 160, 120)  # type: ignore[arg-type]
    rays = lens.rays()
    for v, u in [(0, 0), (60, 80), (119, 3), (10, 150)]:
        assert lens.project(rays[v, u] * 2.5) == pytest.approx([u, v], abs=1e-6)


def test_the_side_edge_is_the_half_field() -> None:
    for model in MODELS:
        lens = Lens(model, 100.0, 160, 120)  # type: ignore[arg-type]
        edge = np.array([math.sin(math.radians(50)), 0.0, math.cos(math.radians(50))])
        pixel = lens.project(edge)
        assert pixel is not None
        u, v = pixel
        assert u == pytest.approx(159.5, abs=1e-6)
        assert v == pytest.approx(59.5)


def test_fisheye_field_exceeds_semi_fisheye_at_the_same_focal_length() -> None:
    semi = Lens("stereographic", 120.0, 160, 120)
    f = semi.f_px
    fish_fov = 2 * math.degrees(80 / f)  # equidistant with the same f
    fish = Lens("equidistant", fish_fov, 160, 120)
    pinhole_fov = 2 * math.degrees(math.atan(80 / f))
    pinhole = Lens("pinhole", pinhole_fov, 160, 120)
    assert fish.f_px == pytest.approx(f) == pytest.approx(pinhole.f_px)
    assert fish.diagonal_field_deg() > semi.diagonal_field_deg() > pinhole.diagonal_field_deg()
    assert fish_fov > 120.0 > pinhole_fov


@pytest.mark.parametrize(
    ("model", "fov", "views"),
    [
        ("pinhole", 80.0, 1),
        ("equidistant", 150.0, 1),
        ("stereographic", 120.0, 1),
        ("equidistant", 150.0, 3),
        ("stereographic", 120.0, 3),
    ],
)
def test_a_rendered_point_lands_where_the_model_says(model: str, fov: float, views: int) -> None:
    """A small red sphere on the white background, at several places in view (in side views
    and across their seams too): centroid ±1 px."""
    client = pb.connect(pb.DIRECT)
    try:
        spec = CameraSpec(link="x", lens=model, fov_deg=fov, render_scale=1.5, render_views=views)
        camera = Camera(spec)
        assert len(camera.warp.views) == views
        radius = 0.01
        shape = pb.createVisualShape(
            pb.GEOM_SPHERE, radius=radius, rgbaColor=(1, 0, 0, 1), physicsClientId=client
        )
        sphere = pb.createMultiBody(0, -1, shape, (0, 0, 0), physicsClientId=client)
        eye = np.zeros(3)
        world_from_camera = np.eye(3)  # looks along world +x, up +z
        half = math.radians(fov) / 2 * 0.8
        seam = math.radians(fov) / 6  # between the centre view and a side one (3 views)
        places = [(0.0, 0.0), (half, 0.0), (-half * 0.7, half * 0.5), (seam, 0.0), (-seam, -0.3)]
        for angle_x, angle_y in places:
            # camera frame: x right (world −y), y down (world −z), z forward (world +x)
            direction_cam = np.array(
                [math.sin(angle_x), math.sin(angle_y) * math.cos(angle_x), 0.0]
            )
            direction_cam[2] = math.sqrt(
                max(0.0, 1 - direction_cam[0] ** 2 - direction_cam[1] ** 2)
            )
            point_cam = direction_cam * 1.0
            point_world = np.array([point_cam[2], -point_cam[0], -point_cam[1]])
            pb.resetBasePositionAndOrientation(
                sphere, point_world, (0, 0, 0, 1), physicsClientId=client
            )
            image = camera.render(client, eye, world_from_camera).astype(float)
            redness = image[..., 0] - image[..., 1]
            mask = redness > 40
            assert mask.sum() > 0, "sphere not visible"
            vs, us = np.nonzero(mask)
            weights = redness[mask]
            centroid = np.array([np.average(us, weights=weights), np.average(vs, weights=weights)])
            expected = camera.lens.project(point_cam)
            assert centroid == pytest.approx(expected, abs=1.0), (angle_x, angle_y)
    finally:
        pb.disconnect(client)
