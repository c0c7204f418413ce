"""A humanoid's kick learning (pass paper §3.2): each kick the robot watches becomes a sample.

Pure core. A ``kick_watch`` task starts a trace of the ball in the robot's view (the kick's
self-motion taken out, :class:`KickTrace`); the selector's ``kicked`` decision says which kick
it made, with the ball's and the pole's image positions before it. Where the trace crossed the
pole's image row is where that kick sends a ball from there: the kick net learns it (backprop
after every kick), is stored, and the task's report carries the kick's error in the image.
"""

from __future__ import annotations

from schemas.commands import RobotDescription
from schemas.cues import VisionCues
from schemas.learning import SelectorDecision
from schemas.tasks import TaskReport, TaskRequest
from services.models.kick_net import KickNet, KickSample
from services.models.names import KICK_MODEL
from services.perception.kick_trace import KickTrace
from services.runtime.outputs import Output, Stored

KICK_TASK = "kick_watch"


class KickLearner:
    """The kick net of one robot, learned from the kicks it watches."""

    def __init__(self, description: RobotDescription, net: KickNet | None = None) -> None:
        kicks = [p for p in description.primitives if p.module == "kick"]
        if not kicks:
            raise ValueError(f"{description.robot} has no kick primitive")
        self.robot = description.robot
        self.spec = kicks[0]
        size = (description.camera.width_px, description.camera.height_px)
        self.net = net or KickNet(size, [p.name for p in self.spec.params])
        self.request: TaskRequest | None = None
        self.trace = KickTrace()

    def on_task(self, request: TaskRequest) -> list[Output]:
        """``kick_watch`` starts watching for a kick; any other task stops it."""
        self.request = request if request.task == KICK_TASK else None
        self.trace = KickTrace()
        return []

    def on_cues(self, cues: VisionCues) -> list[Output]:
        if self.request is not None:
            self.trace.add(cues)
        return []

    def on_decision(self, decision: SelectorDecision) -> list[Output]:
        """The selector's end of a kick module: learn the kick, or report why there is none."""
        request = self.request
        if request is None or decision.module not in ("kick", "kick_learn"):
            return []
        self.request = None
        if decision.reason != "kicked":
            return [self._report(request, decision.reason, {}, finished=False)]
        values = decision.values
        ball = (values["ball_x_px"], values["ball_y_px"])
        pole = (values["pole_x_px"], values["pole_y_px"])
        reached = self.trace.crossing(pole[1])
        if reached is None:
            return [self._report(request, "the ball never rolled towards the pole", {}, False)]
        a = tuple((decision.params[p.name] - p.min) / (p.max - p.min) for p in self.spec.params)
        self.net.learn(KickSample(ball, (float(reached[0]), float(reached[1])), a), request.seed)
        error = float(abs(reached[0] - pole[0]))
        metrics = {"error_px": error, "reached_x_px": float(reached[0]), "pole_x_px": pole[0]}
        stored = Stored(KICK_MODEL, self.net.to_bytes(), "pt", dict(self.net.metrics))
        return [stored, self._report(request, "learned", metrics)]

    def _report(
        self, request: TaskRequest, reason: str, metrics: dict[str, float], finished: bool = True
    ) -> TaskReport:
        return TaskReport(
            robot=self.robot,
            task=KICK_TASK,
            episode=request.episode,
            actions=1,
            finished=finished,
            reason=reason,
            metrics=metrics | {"trace_points": float(len(self.trace.points))},
            attempt=request.attempt,
        )
