"""A humanoid's trap learning (pass paper §3.3): where its traps stop a ball, and rolls watched.

Pure core. Three tasks:

- ``trap_calibrate`` (episodes 0–3): the experimenter holds the ball where a trap stops it, in
  :data:`CALIBRATION` order (left foot at reach 0 and at its full reach, then the right); the
  robot looks and keeps the ball's image position. These give the arrival row (the mean image
  row) and the reach calibration: the image u of each foot's trap per metre of reach.
- ``trap_watch``: the robot stands and watches a ball the experimenter rolls at it; every
  frame's ball centre and time become arrival samples labelled by the roll's own crossing of
  the arrival row (:func:`roll_samples`).
- ``trap_train``: the arrival net is trained on every roll so far and stored with the reach
  calibration (``trap_predictor``).
"""

from __future__ import annotations

import numpy as np

from schemas.commands import PrimitiveCommand, PrimitiveStatus, RobotDescription
from schemas.cues import VisionCues
from schemas.tasks import TaskReport, TaskRequest
from services.models.names import TRAP_MODEL
from services.models.trap_predictor import (
    LEFT,
    RIGHT,
    ReachCalibration,
    TrapSample,
    roll_samples,
    train_predictor,
)
from services.perception.cues import ball_px
from services.runtime.action_driver import ActionDriver, Finished
from services.runtime.outputs import Output, Stored

TRAP_TASKS = ("trap_calibrate", "trap_watch", "trap_train")
CALIBRATION = ((LEFT, 0.0), (LEFT, 1.0), (RIGHT, 0.0), (RIGHT, 1.0))
"""The trap and its reach (a share of the most) the experimenter shows in each calibration
episode."""
LOOK_PRIMITIVE = "idle"
LOOK_S = 0.3
WATCH_S = 4.0
"""How long the robot watches a roll: a 0.3 m/s ball from 1.2 m away arrives in about 4 s."""


class TrapLearner:
    """The arrival net and reach calibration of one robot, learned from what it sees."""

    def __init__(self, description: RobotDescription, driver: ActionDriver | None = None) -> None:
        """``driver``: the one the robot's other learner cores use (command numbers stay unique)."""
        traps = {p.name: p for p in description.primitives if p.module == "trap"}
        if set(traps) != {LEFT, RIGHT}:
            raise ValueError(f"{description.robot} has no trap_left and trap_right")
        self.robot = description.robot
        self.max_reach_m = min(p.params[0].max for p in traps.values())
        camera = description.camera
        self.image_size_px = (float(camera.width_px), float(camera.height_px))
        self.frame_s = camera.period_s
        self.driver = driver or ActionDriver(description.robot)
        self.request: TaskRequest | None = None
        self.shown: dict[int, tuple[float, float, float]] = {}
        """Calibration episode → the ball's image u, v and radius there."""
        self.samples: list[TrapSample] = []
        self.rolls = 0
        self._seen: list[tuple[float, float, float]] = []

    def on_task(self, request: TaskRequest) -> list[Output]:
        """A trap task starts (or trains at once); any other task stops a running one."""
        if self.request is not None:
            self.driver.cancel()
        self.request = None
        if request.task == "trap_train":
            return self._train(request)
        if request.task not in TRAP_TASKS:
            return []
        self.request, self._seen = request, []
        look = WATCH_S if request.task == "trap_watch" else LOOK_S
        return [self._look(look)]

    def on_status(self, status: PrimitiveStatus) -> list[Output]:
        return self._step(self.driver.on_status(status))

    def on_cues(self, cues: VisionCues) -> list[Output]:
        if self.request is not None and self.request.task == "trap_watch":
            ball = ball_px(cues)
            if ball is not None:
                self._seen.append((cues.stamp_s, float(ball[0]), float(ball[1])))
        return self._step(self.driver.on_cues(cues))

    def _look(self, duration_s: float) -> PrimitiveCommand:
        return self.driver.command(LOOK_PRIMITIVE, {"duration": duration_s})

    def _step(self, finished: Finished | None) -> list[Output]:
        request = self.request
        if finished is None or request is None:
            return []
        self.request = None
        if finished.status.state != "done" or finished.cues is None:
            return [self._report(request, f"stopped: {finished.status.state}", {}, False)]
        if request.task == "trap_calibrate":
            return [self._calibrate(request, finished.cues)]
        return [self._roll(request)]

    def _calibrate(self, request: TaskRequest, cues: VisionCues) -> TaskReport:
        blob = cues.blob("ball")
        if blob is None:
            return self._report(request, "trap_calibrate: ball not seen", {}, False)
        radius = float(np.sqrt(blob.area_px / np.pi))
        self.shown[request.episode % len(CALIBRATION)] = (*blob.center_px, radius)
        u, v = blob.center_px
        return self._report(request, "shown", {"u_px": u, "v_px": v})

    @property
    def arrival_row_px(self) -> float | None:
        """The mean image row of the balls the traps stopped (None before calibration)."""
        if not self.shown:
            return None
        return float(np.mean([v for _, v, _ in self.shown.values()]))

    def _roll(self, request: TaskRequest) -> TaskReport:
        row = self.arrival_row_px
        if row is None:
            return self._report(request, "trap_watch: not calibrated", {}, False)
        seen = np.array(self._seen).reshape(-1, 3)
        samples = roll_samples(seen[:, 0], seen[:, 1:], row, roll=self.rolls)
        self.rolls += 1
        self.samples += samples
        reason = "watched" if samples else "the ball never arrived"
        return self._report(request, reason, {"samples": float(len(samples))})

    def calibration(self) -> ReachCalibration:
        """Each foot's image u at the arrival row against reach, from the four shown balls."""
        missing = [i for i in range(len(CALIBRATION)) if i not in self.shown]
        if missing:
            raise ValueError(f"trap calibration episodes {missing} not shown")
        feet: dict[str, tuple[list[float], list[float]]] = {LEFT: ([], []), RIGHT: ([], [])}
        for i, (trap, share) in enumerate(CALIBRATION):
            feet[trap][0].append(share * self.max_reach_m)
            feet[trap][1].append(self.shown[i][0])
        catch_px = 2.0 * float(np.mean([r for _, _, r in self.shown.values()]))
        left, right = (tuple(np.array(x) for x in feet[side]) for side in (LEFT, RIGHT))
        return ReachCalibration.from_trials(left, right, self.max_reach_m, catch_px)  # type: ignore[arg-type]

    def _train(self, request: TaskRequest) -> list[Output]:
        if not self.samples:
            return [self._report(request, "trap_train: no rolls watched", {}, False)]
        try:
            reach = self.calibration()
        except ValueError as exc:
            return [self._report(request, f"trap_train: {exc}", {}, False)]
        predictor = train_predictor(self.samples, self.image_size_px, seed=request.seed)
        predictor.reach = reach
        predictor.metrics["arrival_row_px"] = self.arrival_row_px or 0.0
        stored = Stored(TRAP_MODEL, predictor.to_bytes(), "pt", dict(predictor.metrics))
        return [stored, self._report(request, "trained", dict(predictor.metrics))]

    def _report(
        self, request: TaskRequest, reason: str, metrics: dict[str, float], finished: bool = True
    ) -> TaskReport:
        return request.report(reason, 0, finished, metrics)
