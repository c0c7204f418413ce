"""The kick module: a look, the kick the net or a baseline chooses, a watch, then ``kicked``;
the learner turns the watched trace into a kick-net sample."""

from __future__ import annotations

import numpy as np

from schemas.commands import (
    ParamSpec,
    PrimitiveCommand,
    PrimitiveSpec,
    PrimitiveStatus,
)
from schemas.cues import Blob, VisionCues
from schemas.learning import ModuleRequest, SelectorDecision
from schemas.modules import Outcome
from schemas.tasks import TaskReport, TaskRequest
from services.learner.kicking import WATCHING, KickLearner
from services.models.names import KICK_FLOW_MODEL, KICK_MODEL
from services.models.static_flow import static_flow_from_bytes
from services.runtime.outputs import Stored
from services.selector.kick import KickSelector
from services.selector.module import Out
from tests.learner.approach_fakes import blob, description, frame

YAW = ParamSpec(name="hip_yaw", min=-0.35, max=0.35, unit="rad", meaning="+ to the left")
SWING = ParamSpec(name="swing", min=0.0, max=1.0, unit="1", meaning="speed")


def _humanoid():  # type: ignore[no-untyped-def]
    """The fake humanoid with two kicks of a direction and a swing parameter."""
    base = description()
    kicks = [
        PrimitiveSpec(name=f"kick_{s}", module="kick", params=[YAW, SWING])
        for s in ("left", "right")
    ]
    return base.model_copy(update={"primitives": [*base.primitives, *kicks]})


def _frame(
    seq: int, ball: tuple[float, float] | None, own: tuple[float, float] | None = None
) -> VisionCues:
    """A frame of command ``seq`` with the ball (and its own motion) and the pole at (40, 40–60)."""
    blobs = [Blob(label="pole", center_px=(40.0, 50.0), area_px=40.0, bbox_px=(38, 40, 4, 20))]
    if ball is not None:
        blobs.append(blob("ball", ball, compensated_flow_px=own))
    return frame(seq, blobs)


def _done(selector: KickSelector, command: PrimitiveCommand, frame: VisionCues) -> list[Out]:
    """The frame, then the command's ``done``: what the selector answers."""
    selector.on_cues(frame)
    status = PrimitiveStatus(
        robot="hoap1", command_seq=command.seq, primitive=command.primitive, state="done"
    )
    return selector.on_status(status)


def _kick(module: str) -> tuple[KickSelector, PrimitiveCommand, SelectorDecision]:
    """A kick module up to its kick: the selector, the kick command, its decision."""
    selector = KickSelector(_humanoid())
    [look] = selector.on_request(ModuleRequest(robot="hoap1", module=module, trial=1))
    assert isinstance(look, PrimitiveCommand) and look.primitive == "idle"
    out = _done(selector, look, _frame(look.seq, (70.0, 100.0)))
    decision, command = out
    assert isinstance(decision, SelectorDecision) and isinstance(command, PrimitiveCommand)
    return selector, command, decision


def test_the_ball_left_of_the_middle_is_kicked_with_the_left_foot_then_watched() -> None:
    """Look, kick, watch, ``kicked`` carrying where the ball and the pole were."""
    selector, kick, decision = _kick("kick")
    assert kick.primitive == "kick_left" and decision.values["pole_y_px"] == 60.0
    [watch] = _done(selector, kick, _frame(kick.seq, (70.0, 90.0)))
    assert isinstance(watch, PrimitiveCommand) and watch.primitive == "idle"
    assert watch.params["duration"] == 4.0
    [end] = _done(selector, watch, _frame(watch.seq, None))
    assert isinstance(end, SelectorDecision) and end.reason == "kicked"
    assert selector.module is None


def test_the_baselines_aim_straight_and_at_the_pole() -> None:
    """kick_zero swings straight ahead; kick_geometric swings left for a pole left of the ball."""
    _, zero, _ = _kick("kick_zero")
    _, aimed, _ = _kick("kick_geometric")
    assert abs(zero.params["hip_yaw"]) < 1e-9
    assert aimed.params["hip_yaw"] > 0.1


def test_the_partner_baseline_aims_at_the_partners_knees() -> None:
    """kick_partner_geometric swings towards the knees, not the pole: left of the ball here."""
    selector = KickSelector(_humanoid())
    request = ModuleRequest(robot="hoap1", module="kick_partner_geometric", trial=1)
    [look] = selector.on_request(request)
    assert isinstance(look, PrimitiveCommand)
    seen = frame(look.seq, [blob("ball", (70.0, 100.0)), blob("knee", (20.0, 40.0))])
    decision, kick = _done(selector, look, seen)
    assert isinstance(decision, SelectorDecision) and isinstance(kick, PrimitiveCommand)
    assert decision.values["pole_x_px"] == 20.0 and kick.params["hip_yaw"] > 0.1


def test_learning_kicks_draw_the_swing_over_its_range_and_aim_with_the_net() -> None:
    """kick_learn tries every pace (the swing at random, seeded by the trial); kick asks the net
    (untrained: the middle) for the pace of ``pace_s``."""
    swings = set()
    for trial in range(8):
        selector = KickSelector(_humanoid())
        [look] = selector.on_request(ModuleRequest(robot="hoap1", module="kick_learn", trial=trial))
        assert isinstance(look, PrimitiveCommand)
        _, kick = _done(selector, look, _frame(look.seq, (70.0, 100.0)))
        assert isinstance(kick, PrimitiveCommand)
        swings.add(round(kick.params["swing"], 3))
    assert len(swings) >= 6 and min(swings) < 0.25 and max(swings) > 0.75
    _, kick, _ = _kick("kick")
    assert kick.params["swing"] == 0.5


def test_a_watched_kick_teaches_the_kick_net() -> None:
    """The trace's crossing of the pole's row and its time are the sample; the net is stored,
    its error and time told."""
    learner = KickLearner(_humanoid())
    [ack] = learner.on_task(TaskRequest(robot="hoap1", task="kick_watch", episode=1))
    assert isinstance(ack, TaskReport) and ack.reason == WATCHING and not ack.finished
    learner.on_cues(_frame(1, (70.0, 100.0)).model_copy(update={"stamp_s": 0.1}))
    for k in range(2, 8):
        seen = _frame(k, (0.0, 0.0), own=(-4.0, -8.0))
        learner.on_cues(seen.model_copy(update={"stamp_s": 0.1 * k}))
    _, _, decision = _kick("kick")
    assert learner.on_decision(decision) == [], "the kick's start is no end"
    out = learner.on_decision(
        decision.model_copy(update={"reason": "kicked", "outcome": Outcome.kicked})
    )
    stored, report = out
    assert isinstance(stored, Stored) and stored.model_name == KICK_MODEL
    assert isinstance(report, TaskReport) and report.finished
    assert abs(report.metrics["reached_x_px"] - 50.0) < 1e-6  # 40 px up at 1 px left per 2 px
    assert abs(report.metrics["error_px"] - 10.0) < 1e-6
    assert learner.net.metrics["kicks"] == 1.0
    assert report.metrics["rolling_s"] == learner.net.samples[0].rolling_s
    assert abs(report.metrics["rolling_s"] - 0.4) < 1e-6  # row 68, 0.8 of the way, 4 frames on


def test_the_kicks_frames_become_the_kicks_static_flow() -> None:
    """The raw flow of each frame of the kick command, median over kicks, stored per frame."""
    learner = KickLearner(_humanoid())
    for kick, sway in enumerate((2.0, 4.0, 3.0)):
        learner.on_task(TaskRequest(robot="hoap1", task="kick_watch", episode=kick))
        learner.on_cues(_frame(10 * kick, (70.0, 100.0)))
        seq = 10 * kick + 1
        learner.on_status(
            PrimitiveStatus(robot="hoap1", command_seq=seq, primitive="kick_left", state="running")
        )
        for k in range(3 + kick):  # the kick's frames: their flow sways out by ``sway``·k
            frame = _frame(seq, (70.0, 100.0 - 8.0 * k), own=(0.0, -8.0))
            learner.on_cues(frame.model_copy(update={"flow_px": np.full((24, 2), sway * k)}))
        learner.on_cues(_frame(seq + 1, (70.0, 20.0), own=(0.0, -8.0)))
        _, _, decision = _kick("kick")
        out = learner.on_decision(
            decision.model_copy(update={"reason": "kicked", "outcome": Outcome.kicked})
        )
    flows = [o for o in out if isinstance(o, Stored) and o.model_name == KICK_FLOW_MODEL]
    [flow] = static_flow_from_bytes(flows[0].payload).values()
    assert flow.shape == (5, 24, 2), "one N×2 per frame of the longest kick"
    np.testing.assert_allclose(flow[:, 0, 0], [0.0, 3.0, 6.0, 10.5, 12.0])  # lacking frames: NaN


def test_a_pass_is_watched_for_a_second_a_learning_kick_to_its_end() -> None:
    """kick_partner turns to receiving after pass_watch_s; the other kicks watch for watch_s."""
    for module, watch_s in (("kick_partner_geometric", 1.0), ("kick", 4.0)):
        selector = KickSelector(_humanoid())
        [look] = selector.on_request(ModuleRequest(robot="hoap1", module=module, trial=1))
        assert isinstance(look, PrimitiveCommand)
        seen = frame(look.seq, [blob("ball", (70.0, 100.0)), blob("knee", (20.0, 40.0))])
        seen.blobs.append(_frame(look.seq, None).blobs[0])
        _, kick = _done(selector, look, seen)
        assert isinstance(kick, PrimitiveCommand)
        [watch] = _done(selector, kick, _frame(kick.seq, (70.0, 90.0)))
        assert isinstance(watch, PrimitiveCommand) and watch.params["duration"] == watch_s
