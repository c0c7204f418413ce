"""Every colour the sim paints on an object meant to be seen is one the vision classifies as
that object: the world files' and the specs' defaults, and the humanoids' knee caps."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from services.vision.colour import DEFAULT_COLOURS, detect_blobs
from sim import spec
from sim.spec import COLOURS
from sim.world import WORLDS_DIR, BallSpec, ObstacleSpec, PoleSpec, TargetSpec, load_world

Seen = tuple[str, tuple[float, ...], str | None]
"""(where and colour, its RGBA, the vision's label for it; None: any one label)."""


def _named(where: str, colour: str, label: str | None) -> Seen:
    return (f"{where} ({colour})", COLOURS[colour], label)


def _painted() -> list[Seen]:
    """Each seen object's colour, with the label it is meant to get."""
    origin = (0.0, 0.0)
    seen = [
        _named("default ball", BallSpec().color, "ball"),
        _named("default pole", PoleSpec(xy_m=origin).color, "pole"),
        _named("default target", TargetSpec(xy_m=origin).color, "target"),
        _named("default obstacle", ObstacleSpec(name="o", xy_m=origin).color, "obstacle"),
    ]
    for path in sorted(WORLDS_DIR.glob("*.toml")):
        world = load_world(path)
        if world.ball is not None:
            seen.append(_named(f"{world.name} ball", world.ball.color, "ball"))
        seen += [_named(f"{world.name} pole", p.color, "pole") for p in world.poles]
        if world.target is not None:
            seen.append(_named(f"{world.name} target", world.target.color, "target"))
        # An obstacle may stand in for a body (the approach's post is a partner's knee).
        seen += [_named(f"{world.name} {o.name}", o.color, None) for o in world.obstacles]
    for path in sorted(spec.ROBOTS_DIR.glob("*.toml")):
        body = spec.load(path)
        seen += [
            (f"{body.name} {link.name}", link.rgba, "knee")
            for link in body.links
            if "knee" in link.name
        ]
    return seen


def _labels(rgba: tuple[float, ...]) -> list[str]:
    """The vision's labels on a patch of one sim colour, as an unlit render draws it."""
    rgb = np.full((8, 8, 3), np.round(np.array(rgba[:3]) * 255), dtype=np.uint8)
    return [b.label for b in detect_blobs(cv2.cvtColor(rgb, cv2.COLOR_RGB2HSV), DEFAULT_COLOURS)]


@pytest.mark.parametrize(("where", "rgba", "label"), _painted(), ids=[s[0] for s in _painted()])
def test_each_seen_colour_is_one_vision_class(
    where: str, rgba: tuple[float, ...], label: str | None
) -> None:
    """The colour falls in exactly one colour class, and in the object's own where it has one."""
    labels = _labels(rgba)
    assert len(labels) == 1, f"{where} is seen as {labels}"
    assert label is None or labels == [label], f"{where} is seen as {labels}"


def test_every_knee_cap_is_checked() -> None:
    """The scan finds the humanoids' knee caps (a renamed link would drop out silently)."""
    assert sum(label == "knee" for _, _, label in _painted()) >= 4
