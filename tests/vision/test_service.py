"""The vision adapter on the in-memory bus: frames in, cues out, bad frames counted."""

from __future__ import annotations

import numpy as np

from schemas import keys
from schemas.codec import decode, encode
from schemas.commands import PrimitiveStatus
from schemas.cues import VisionCues
from services.runtime import MemoryBroker, MemoryBus, Node
from services.vision.service import VisionSettings, attach
from tests.vision.vision_scenes import camera_frame, robot_description, textured_scene


def test_frames_in_cues_out_bad_frames_counted(rng: np.random.Generator) -> None:
    broker = MemoryBroker()
    settings = VisionSettings(world="w", robot="r1", humanoid_grid=(4, 3))
    node = Node(MemoryBus(broker), "vision", "r1", "w")
    attach(node, settings, robot_description("humanoid"))
    sim = MemoryBus(broker)
    got: list[VisionCues] = []
    sim.subscribe(keys.cues("w", "r1"), lambda _k, payload: got.append(decode(payload, VisionCues)))
    status = PrimitiveStatus(robot="r1", command_seq=1, primitive="walk", state="running")
    sim.put(keys.primitive_status("w", "r1"), encode(status))
    good = textured_scene(rng, 0, 0, (60, 50))
    sim.put(keys.camera("w", "r1"), encode(camera_frame(good, 0, command_seq=1)))
    small = camera_frame(good, 1).model_copy(update={"image": np.zeros((60, 80, 3), np.uint8)})
    sim.put(keys.camera("w", "r1"), encode(small))
    sim.put(keys.camera("w", "r1"), b"\x93garbage")
    sim.put(keys.camera("w", "r1"), encode(camera_frame(good, 2, command_seq=1)))
    node.drain()
    assert [c.frame_index for c in got] == [0, 2]
    assert got[1].flow_px.shape == (12, 2)
    assert np.abs(np.nanmedian(got[1].flow_px, axis=0)).max() < 0.1  # same frame twice
    health = node.health()
    assert health.handler_errors == 1 and health.dropped_invalid == 1
    node.close()
    sim.close()
