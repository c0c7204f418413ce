"""A humanoid's kick learning (pass paper §3.2): each kick the robot watches becomes a sample.

Pure core. A ``kick_watch`` task starts a trace of the ball in the robot's view (the kick's
self-motion taken out, :class:`KickTrace`); the selector's ``kicked`` decision says which kick
it made, with the ball's and the pole's image positions before it. Where the trace crossed the
pole's image row is where that kick sends a ball from there, and the time it took to get most
of the way (:func:`pace_row_px`) its pace: the kick net learns both (backprop after every
kick), is stored, and the task's report carries the kick's error in the image and its time.

Every kick also shows the robot how its own sway moves the static scene: the raw flow of each
frame of the kick, whose per-frame median over the kicks so far is stored as the kicks' static
flow (``kick_static_flow``); the vision subtracts it from the next kick's frames.
"""

from __future__ import annotations

import numpy as np

from schemas.commands import PrimitiveStatus, RobotDescription
from schemas.cues import VisionCues
from schemas.learning import SelectorDecision
from schemas.modules import Module, Outcome
from schemas.tasks import Task, TaskReport, TaskRequest
from services.models.kick_net import KickNet, KickRanges, KickSample, pace_row_px
from services.models.names import KICK_FLOW_MODEL, KICK_MODEL
from services.models.static_flow import per_frame_median, static_flow_bytes
from services.perception.kick_trace import KickTrace
from services.runtime.outputs import Output, Stored

KICK_TASK: Task = "kick_watch"
WATCHING = "watching"
"""The reason of the report that acknowledges a ``kick_watch``; the kick's report follows."""


class KickLearner:
    """The kick net of one robot, learned from the kicks it watches."""

    def __init__(
        self,
        description: RobotDescription,
        net: KickNet | None = None,
        flows: dict[str, np.ndarray] | None = None,
    ) -> None:
        """``net`` and ``flows``: the stored kick net and kick static flows to go on from (a
        restarted learner; the stored flow counts as one kick's)."""
        kicks = [p for p in description.primitives if p.module == "kick"]
        if not kicks:
            raise ValueError(f"{description.robot} has no kick primitive")
        self.robot = description.robot
        self.ranges = KickRanges.of(kicks)
        size = (description.camera.width_px, description.camera.height_px)
        self.net = net or KickNet(size, self.ranges.names)
        self.request: TaskRequest | None = None
        self.trace = KickTrace()
        self.kick_seq: tuple[int, str] | None = None
        """The command seq and primitive of the kick being watched."""
        self.frames: list[np.ndarray] = []
        self.flow_runs: dict[str, list[np.ndarray]] = {k: [v] for k, v in (flows or {}).items()}
        """Per kick primitive, the raw flow of every frame of each kick so far (F×N×2)."""

    def on_task(self, request: TaskRequest) -> list[Output]:
        """``kick_watch`` starts watching for a kick, and says so (the experimenter then asks
        for the kick); any other task stops it."""
        self.request = request if request.task == KICK_TASK else None
        self.trace, self.kick_seq, self.frames = KickTrace(), None, []
        if self.request is None:
            return []
        return [self._report(request, WATCHING, {}, finished=False)]

    def on_status(self, status: PrimitiveStatus) -> list[Output]:
        """Which command is the kick, so its frames' flow is kept."""
        kick = status.state == "running" and status.primitive.startswith("kick_")
        if self.request is not None and kick:
            self.kick_seq = (status.command_seq, status.primitive)
        return []

    def on_cues(self, cues: VisionCues) -> list[Output]:
        if self.request is not None:
            self.trace.add(cues)
            if self.kick_seq is not None and cues.command_seq == self.kick_seq[0]:
                self.frames.append(np.asarray(cues.flow_px, dtype=np.float64))
        return []

    def on_decision(self, decision: SelectorDecision) -> list[Output]:
        """The selector's end of a kick module: learn the kick, or report why there is none."""
        request = self.request
        ending = decision.outcome is not None  # not the kick's start
        if request is None or decision.module not in (Module.kick, Module.kick_learn) or not ending:
            return []
        self.request = None
        if decision.outcome != Outcome.kicked:
            return [self._report(request, decision.reason, {}, finished=False)]
        flows = self._static_flow()  # the sway is the same whatever the ball did
        values = decision.values
        ball = (values["ball_x_px"], values["ball_y_px"])
        pole = (values["pole_x_px"], values["pole_y_px"])
        reached = self.trace.crossing(pole[1])
        rolling_s = self.trace.rolling_s(pace_row_px(ball, pole))
        if reached is None or rolling_s is None:
            missed = self._report(request, "the ball never rolled towards the pole", {}, False)
            return [*flows, missed]
        a = self.ranges.unit(decision.params)
        point = (float(reached[0]), float(reached[1]))
        self.net.learn(KickSample(ball, point, a, rolling_s), request.seed)
        error = float(abs(reached[0] - pole[0]))
        metrics = {"error_px": error, "reached_x_px": point[0], "pole_x_px": pole[0]}
        metrics["rolling_s"] = rolling_s
        stored = Stored(KICK_MODEL, self.net.to_bytes(), "pt", dict(self.net.metrics))
        return [*flows, stored, self._report(request, "learned", metrics)]

    def _static_flow(self) -> list[Output]:
        """This kick's frames join the static flow of its primitive; the new flows, stored."""
        if self.kick_seq is None or not self.frames:
            return []
        self.flow_runs.setdefault(self.kick_seq[1], []).append(np.stack(self.frames))
        flows = {name: per_frame_median(runs) for name, runs in self.flow_runs.items()}
        metrics = {f"kicks/{name}": float(len(runs)) for name, runs in self.flow_runs.items()}
        return [Stored(KICK_FLOW_MODEL, static_flow_bytes(flows), "npz", metrics)]

    def _report(
        self, request: TaskRequest, reason: str, metrics: dict[str, float], finished: bool = True
    ) -> TaskReport:
        return request.report(
            reason, 1, finished, metrics | {"trace_points": float(len(self.trace.points))}
        )
