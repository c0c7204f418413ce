"""Recording the bus to MCAP and replaying one service against the recording."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
from mcap.reader import make_reader
from typer.testing import CliRunner

from orchestrator import replay
from orchestrator.cli import app
from orchestrator.record import BusRecording, Recorder
from orchestrator.sketch.experiment import Experimenter, Start
from orchestrator.sketch.run import ROBOT, WORLD, SketchGraph
from schemas import keys
from schemas.codec import encode
from schemas.commands import PrimitiveStatus
from schemas.cues import VisionCues
from schemas.tasks import TaskRequest
from schemas.topics import topic_for_key
from services.runtime import MemoryBroker, MemoryBus, Node
from services.vision.service import VisionSettings, attach
from tests.vision.vision_scenes import camera_frame, robot_description, textured_scene

W, R = "w", "r1"


def _stray_cues() -> bytes:
    """Cues no vision of the recording computed."""
    flow = np.zeros((12, 2))
    cues = VisionCues(
        robot=R,
        frame_index=7,
        command_seq=1,
        flow_centers_px=flow,
        flow_px=flow,
        compensated_flow_px=flow,
        latency_s=0.0,
    )
    return encode(cues)


def _record_vision(path: Path, stray: bool = False) -> Recorder:
    """A fake sim's status and frames through a humanoid's vision, recorded (with a bad
    frame, and with ``stray`` a cue from another publisher)."""
    broker = MemoryBroker()
    node = Node(MemoryBus(broker), "vision", R, W)
    attach(
        node, VisionSettings(world=W, robot=R, store_dir=path.parent), robot_description("humanoid")
    )
    sim = MemoryBus(broker)
    sim.queryable(keys.description(W, R), lambda _key: encode(robot_description("humanoid")))
    with Recorder(path) as recorder:
        recording = BusRecording(recorder, MemoryBus(broker), W)
        status = PrimitiveStatus(robot=R, command_seq=1, primitive="walk", state="running")
        sim.put(keys.primitive_status(W, R), encode(status))
        scene = textured_scene(np.random.default_rng(0), 0, 0, (60, 50))
        for index in range(3):
            sim.put(keys.camera(W, R), encode(camera_frame(scene, index, command_seq=1)))
            node.drain()
        sim.put(keys.camera(W, R), b"\x93garbage")
        if stray:
            sim.put(keys.cues(W, R), _stray_cues())
        recording.close()
    node.close()
    return recorder


def test_recorder_writes_a_channel_per_key_with_its_json_schema(tmp_path: Path) -> None:
    path = tmp_path / "run.mcap"
    recorder = _record_vision(path)
    assert recorder.skipped == {keys.camera(W, R): 1}  # the bad frame, counted and skipped
    description = keys.description(W, R)
    assert recorder.written == {
        keys.primitive_status(W, R): 1,
        keys.camera(W, R): 3,
        keys.cues(W, R): 3,
        description: 1,
    }
    with path.open("rb") as stream:
        reader = make_reader(stream)
        summary = reader.get_summary()
        assert summary is not None
        for channel in summary.channels.values():
            schema = summary.schemas[channel.schema_id]
            model = topic_for_key(channel.topic).model  # type: ignore[union-attr]
            assert channel.message_encoding == "msgpack"
            assert (schema.name, schema.encoding) == (model.__name__, "jsonschema")
            assert json.loads(schema.data) == model.model_json_schema()
        read = list(reader.iter_messages())
    assert len(read) == 8
    frames = [m for _, c, m in read if c.topic == keys.camera(W, R)]
    assert [m.publish_time for m in frames] == [0, 100_000_000, 200_000_000]
    log_times = [m.log_time for _, _, m in read]
    assert log_times == sorted(log_times)


def test_replay_of_vision_is_identical_and_a_stray_message_is_a_difference(
    tmp_path: Path,
) -> None:
    _record_vision(tmp_path / "clean.mcap")
    recording = replay.read(tmp_path / "clean.mcap")
    target = replay.target(f"vision-{R}", tmp_path / "no-compose.yaml", recording)
    result = replay.replay(recording, target, None)
    cues = keys.cues(W, R)
    assert result["identical"], result
    assert result["fed"] == {keys.primitive_status(W, R): 1, keys.camera(W, R): 3}
    assert result["outputs"][cues]["replayed"] == 3
    _record_vision(tmp_path / "stray.mcap", stray=True)
    stray = replay.replay(replay.read(tmp_path / "stray.mcap"), target, None)
    assert not stray["identical"]
    assert stray["outputs"][cues] == {
        "recorded": 4,
        "replayed": 3,
        "identical": False,
        "first_difference": {"index": 3, "ends_first": "replayed"},
        "also_published_by": [],
    }


def test_first_difference_names_the_fields() -> None:
    a = TaskRequest(robot="mobile", task="wander", episode=1, seed=3)
    b = a.model_copy(update={"seed": 4})
    assert replay.first_difference([a, a], [a, b]) == {"index": 1, "fields": ["seed"]}
    assert replay.first_difference([a], [a]) is None


def test_replay_command_exits_0_when_identical_and_2_on_a_user_mistake(tmp_path: Path) -> None:
    path = tmp_path / "run.mcap"
    _record_vision(path)
    runner = CliRunner()
    ok = runner.invoke(app, ["replay", str(path), "--only", f"vision-{R}"])
    assert ok.exit_code == 0, ok.output
    assert json.loads(ok.output.strip().splitlines()[-1])["identical"]
    missing = runner.invoke(app, ["replay", str(tmp_path / "none.mcap"), "--only", "vision-r1"])
    assert missing.exit_code == 2 and "does not exist" in missing.output
    unknown = runner.invoke(app, ["replay", str(path), "--only", "painter-r1"])
    assert unknown.exit_code == 2 and "SERVICE-ROBOT" in unknown.output
    (tmp_path / "junk.mcap").write_bytes(b"not mcap")
    junk = runner.invoke(app, ["replay", str(tmp_path / "junk.mcap"), "--only", "vision-r1"])
    assert junk.exit_code == 2 and "not a readable MCAP" in junk.output


def _record_wander(path: Path, run_dir: Path, actions: int, seed: int) -> None:
    """A short in-process stage-1 wander of the sketch, recorded."""
    graph = SketchGraph(run_dir, seed)
    try:
        with Recorder(path) as recorder:
            recording = BusRecording(recorder, MemoryBus(graph.broker), WORLD)
            ex = Experimenter(graph.orchestrator, WORLD, ROBOT, pump=graph.pump)
            report = ex.wander(Start((-1.0, 0.0), 0.0), actions, seed, lambda _: None)
            assert report.finished
            recording.close()
    finally:
        graph.close()


def test_a_recorded_sketch_wander_replays_identically(tmp_path: Path) -> None:
    path = tmp_path / "wander.mcap"
    _record_wander(path, tmp_path / "run", actions=30, seed=1)
    with path.open("rb") as stream:
        reader = make_reader(stream)
        summary = reader.get_summary()
        assert summary is not None
        counted = sum(summary.statistics.channel_message_counts.values())  # type: ignore[union-attr]
        assert sum(1 for _ in reader.iter_messages()) == counted
        topics = {c.topic for c in summary.channels.values()}
    assert {keys.camera(WORLD, ROBOT), keys.description(WORLD, ROBOT)} <= topics
    recording = replay.read(path)
    compose_file = Path(__file__).resolve().parents[2] / "compose" / "process-compose.yaml"
    for process in ("vision-mobile", "learner-mobile"):
        result = replay.replay(recording, replay.target(process, compose_file, recording), None)
        assert result["identical"], result
    learned = result["outputs"]
    assert learned[keys.models(WORLD, ROBOT)]["replayed"] == 1
    assert learned[keys.cmd(WORLD, ROBOT)]["replayed"] >= 30
