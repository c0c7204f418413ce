"""One valid instance of every bus model, so round-trip and bad-input tests cover them all."""

from __future__ import annotations

import msgpack
import numpy as np

from schemas.base import Message
from schemas.codec import encode
from schemas.commands import (
    CameraInfo,
    FixtureAck,
    ParamSpec,
    PrimitiveCommand,
    PrimitiveSpec,
    PrimitiveStatus,
    RobotDescription,
    SimClock,
    SimFixture,
)
from schemas.cues import Blob, TrackedTarget, VisionCues
from schemas.health import DeliveryProbe, ServiceHealth
from schemas.learning import (
    BehaviorSeen,
    BehaviorState,
    ModelAnnouncement,
    ModuleRequest,
    SelectorDecision,
    TeamMessage,
)
from schemas.modules import Role
from schemas.referee import BodyPose, OverviewImage, RefereeEvent, RefereeState
from schemas.sensors import CameraImage, Proprioception
from schemas.tasks import TaskReport, TaskRequest


def example(model: type[Message], rng: np.random.Generator) -> Message:
    """A valid ``model`` with random contents."""
    flow = rng.normal(size=(24, 2)).astype(np.float32)
    flow[3] = np.nan
    makers = {
        CameraImage: lambda: CameraImage(
            robot="hoap1",
            frame_index=3,
            command_seq=2,
            lens_id="fisheye",
            image=rng.integers(0, 255, (120, 160, 3), dtype=np.uint8),
        ),
        Proprioception: lambda: Proprioception(
            robot="hoap2",
            command_seq=1,
            joint_angles_rad=rng.normal(size=23),
            joint_velocities_rad_s=rng.normal(size=23),
            foot_forces_n=rng.random((2, 4)).astype(np.float32),
            cop_in_foot_m=rng.normal(size=(2, 2)),
            torso_roll_rad=0.01,
        ),
        PrimitiveCommand: lambda: PrimitiveCommand(
            robot="hoap1", primitive="forward_walk_left", params={"stride_m": 0.03}
        ),
        PrimitiveStatus: lambda: PrimitiveStatus(
            robot="hoap1", command_seq=4, primitive="kick_right", state="done", duration_s=0.6
        ),
        RobotDescription: lambda: RobotDescription(
            robot="mobile",
            spec_name="mobile",
            body_kind="mobile",
            joint_count=2,
            height_m=0.2,
            camera=CameraInfo(
                width_px=160, height_px=120, lens_id="pinhole", fov_deg=60.0, period_s=0.1
            ),
            primitives=[
                PrimitiveSpec(
                    name="drive",
                    module="drive",
                    params=[ParamSpec(name="left", min=-2, max=2, unit="level", meaning="")],
                )
            ],
        ),
        SimClock: lambda: SimClock(step=10, running_robots=["hoap1"], waiting_robots=[]),
        SimFixture: lambda: SimFixture(action="roll_ball", speed_m_s=0.5, heading_rad=3.1),
        FixtureAck: lambda: FixtureAck(fixture_seq=3, ok=True),
        VisionCues: lambda: VisionCues(
            robot="hoap1",
            frame_index=9,
            command_seq=4,
            blobs=[Blob(label="ball", center_px=(80.5, 60.0), area_px=30, bbox_px=(1, 2, 3, 4))],
            flow_centers_px=rng.integers(0, 160, (24, 2)).astype(np.float32),
            flow_px=flow,
            compensated_flow_px=flow,
            targets=[TrackedTarget(label="target", lost=False, center_px=(3, 4), size_px=9)],
            latency_s=0.001,
        ),
        ModelAnnouncement: lambda: ModelAnnouncement(
            robot="hoap1", model_name="som", version=2, path="som/v2.pt", sha256="a" * 64
        ),
        ModuleRequest: lambda: ModuleRequest(robot="hoap1", module="approach"),
        SelectorDecision: lambda: SelectorDecision(
            robot="hoap1", module="approach", candidates=["a", "b"], values={"a": 1.0}
        ),
        BehaviorState: lambda: BehaviorState(robot="hoap2", module="trap", state="waiting"),
        BehaviorSeen: lambda: BehaviorSeen(robot="hoap2", command_seq=4, trial=2),
        TeamMessage: lambda: TeamMessage(
            robot="hoap2", stamp_s=3.1, role=Role.receive, ball_cost_steps=2.5
        ),
        RefereeState: lambda: RefereeState(
            bodies=[BodyPose(name="ball", x_m=1, y_m=2, z_m=0.04, yaw_rad=0)]
        ),
        RefereeEvent: lambda: RefereeEvent(kind="fall", robot="hoap1"),
        OverviewImage: lambda: OverviewImage(
            frame_index=3, image=rng.integers(0, 255, (24, 32, 3), dtype=np.uint8)
        ),
        DeliveryProbe: lambda: DeliveryProbe(host="hoap1", nonce=7),
        ServiceHealth: lambda: ServiceHealth(
            service="vision",
            robot="hoap1",
            pid=1,
            uptime_s=3,
            received=5,
            published=4,
            dropped_invalid=1,
        ),
        TaskRequest: lambda: TaskRequest(robot="mobile", task="pursue", episode=2, epsilon=0.1),
        TaskReport: lambda: TaskReport(robot="mobile", task="pursue", episode=2, actions=40),
    }
    return makers[model]()


def broken_image_payloads() -> dict[str, bytes]:
    """Payloads on a camera key that must not decode as a CameraImage, by what is wrong."""
    good = msgpack.unpackb(encode(example(CameraImage, np.random.default_rng(2))), raw=False)
    short_data = dict(good, image=dict(good["image"], data=good["image"]["data"][:-1]))
    wrong_shape = dict(good, image=dict(good["image"], shape=[120, 160, 4]))
    bad_dtype = dict(good, image=dict(good["image"], dtype="<c16"))
    missing = {k: v for k, v in good.items() if k != "robot"}
    wrong_type = dict(good, frame_index="three")
    extra = dict(good, secret=1)
    grey = dict(good, image=dict(good["image"], shape=[120, 480]))
    pack = msgpack.packb
    return {
        "truncated": encode(example(CameraImage, np.random.default_rng(3)))[:100],
        "not msgpack": b"\xc1\xc1\xc1",
        "not a map": pack([1, 2, 3]),
        "bytes do not match shape": pack(short_data),
        "shape does not match bytes": pack(wrong_shape),
        "dtype off the wire list": pack(bad_dtype),
        "missing field": pack(missing),
        "wrong field type": pack(wrong_type),
        "unknown field": pack(extra),
        "not RGB": pack(grey),
        "50 MB": b"\x00" * (50 * 1024 * 1024),
    }
