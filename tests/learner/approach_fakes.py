"""Fakes shared by the approach tests: a humanoid description, synthetic samples, cues."""

from __future__ import annotations

import numpy as np

from schemas.commands import CameraInfo, ParamSpec, PrimitiveSpec, RobotDescription
from schemas.cues import Blob, VisionCues
from services.models.approach_maps import Samples

WALKS = [
    f"{kind}_{side}"
    for kind in ("curve_walk", "forward_walk", "side_step")
    for side in ("left", "right")
]


def description(robot: str = "hoap1") -> RobotDescription:
    """A humanoid with the six walking primitives (two parameters in [0, 1]), stand and idle."""
    unit = [ParamSpec(name=n, min=0.0, max=1.0, unit="1", meaning=n) for n in ("p1", "p2")]
    walks = [PrimitiveSpec(name=n, module="approach", params=unit) for n in WALKS]
    idle = PrimitiveSpec(
        name="idle",
        module="idle",
        params=[ParamSpec(name="duration", min=0.1, max=5.0, unit="s", meaning="how long")],
    )
    return RobotDescription(
        robot=robot,
        spec_name=robot,
        body_kind="humanoid",
        joint_count=20,
        height_m=0.48,
        camera=CameraInfo(width_px=160, height_px=120, lens_id="x", fov_deg=160, period_s=0.1),
        primitives=[*walks, PrimitiveSpec(name="stand", module="idle"), idle],
    )


def linear_samples(
    primitives: list[str], matrices: dict[str, np.ndarray], count: int, seed: int = 0
) -> Samples:
    """Δr = M_i a (pixels), everywhere in the image: a known map to learn."""
    rng = np.random.default_rng(seed)
    names = np.repeat(primitives, count)
    a = rng.uniform(0.0, 1.0, (len(names), 2))
    r = rng.uniform((10.0, 10.0), (150.0, 110.0), (len(names), 2))
    dr = np.array([matrices[p] @ x for p, x in zip(names, a, strict=True)])
    return Samples(names, a, r, dr, np.ones(len(names), dtype=bool))


def frame(
    seq: int,
    blobs: list[Blob],
    stamp_s: float = 0.0,
    last: bool = True,
    windows: int = 24,
    robot: str = "hoap1",
) -> VisionCues:
    """A frame of ``robot``'s command ``seq`` with these blobs and still flow at ``windows``
    windows."""
    zero = np.zeros((windows, 2))
    return VisionCues(
        stamp_s=stamp_s,
        robot=robot,
        frame_index=seq,
        command_seq=seq,
        last_of_command=last,
        blobs=blobs,
        flow_centers_px=zero,
        flow_px=zero,
        compensated_flow_px=zero,
        latency_s=0.0,
    )


def blob(label: str, centre_px: tuple[float, float], **motion: object) -> Blob:
    """A small blob of ``label`` at ``centre_px`` (``motion``: its flow fields)."""
    x, y = centre_px
    box = (int(x) - 2, int(y) - 2, 4, 4)
    return Blob(label=label, center_px=centre_px, area_px=20.0, bbox_px=box, **motion)  # type: ignore[arg-type]


def cues(
    ball_px: tuple[float, float] | None, knee_px: tuple[float, float] | None, seq: int = 1
) -> VisionCues:
    """The last frame of command ``seq`` with a ball and a knee blob where given."""
    blobs = [blob(name, at) for name, at in (("ball", ball_px), ("knee", knee_px)) if at]
    return frame(seq, blobs)
