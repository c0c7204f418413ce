"""The selector's trap module (pass paper §3.3): watch the coming ball, predict, trap in time.

Pure core, no I/O. The robot stands and looks in ``period_s`` steps (the paper's 0.3 s); at
the end of each look the ball's image position and motion now and one look earlier go to the
trap predictor, whose arrival u and time left choose ``trap_left``/``trap_right`` and the reach
(:class:`TrapDecision`); the trap starts once waiting one more look would be late. Only a
ball coming towards the robot (its image row growing by ``coming_px`` a look) is predicted: one
lying still or rolling away is watched, and one that has not come for ``wait_s`` ends the
module with ``ball_never_came``. Every prediction is logged (reason ``predict``) so the
experimenter can score it. A ball predicted beyond what the body reaches ends the module with
``unreachable`` (no flailing). After the trap the robot holds and looks until the ball lies
still: ``trapped`` when it lies no farther up the image than where it was trapped (it came
in and stayed), ``unreachable`` when it lies still beyond (it bounced off). The baseline
``trap_fixed_line`` traps with the foot on the ball's side, at no reach, once a coming ball's
image crosses a fixed row, and holds the same way.
"""

from __future__ import annotations

from typing import ClassVar

import numpy as np
from pydantic import BaseModel, Field

from schemas.commands import RobotDescription
from schemas.cues import VisionCues
from schemas.learning import ModuleRequest, SelectorDecision
from schemas.modules import Module, Outcome
from services.models.approach_maps import ApproachMaps
from services.models.names import MAPS_MODEL, TRAP_MODEL
from services.models.trap_predictor import (
    LEFT,
    RIGHT,
    BallSighting,
    Prediction,
    TrapDecision,
    TrapObservation,
    TrapPredictor,
)
from services.runtime.model_follow import Codecs
from services.selector.home import Home
from services.selector.module import LOOK_PRIMITIVE, ModuleRunner, Out, out_of_view


class TrapConfig(BaseModel):
    """The trap module's timing."""

    period_s: float = Field(default=0.3, gt=0.0, description="Time between predictions.")
    lead_s: float = Field(
        default=0.6,
        gt=0.0,
        description="Time the trap primitive takes to get the foot out (weight shift, swing).",
    )
    wait_s: float = Field(default=8.0, gt=0.0, description="Longest wait for a ball to come.")
    coming_px: float = Field(
        default=0.5, ge=0.0, description="Growth of the ball's image row over a look: coming."
    )
    still_px: float = Field(
        default=1.0, gt=0.0, description="Motion of the ball over a look below which it is still."
    )
    hold_s: float = Field(
        default=3.0, gt=0.0, description="Longest hold after the trap for the ball to lie still."
    )
    home: bool = Field(
        default=True,
        description="While the ball does not come, step back while the partner's knees lie more "
        "than home_px lower in the image than at the first sight of them (home_own_steps).",
    )
    home_px: float = Field(
        default=2.0, gt=0.0, description="How much nearer than at the start the partner may be."
    )
    home_own_steps: bool = Field(
        default=True,
        description="Step back only as far as the robot's own steps brought it nearer, by its "
        "forward nets (services/selector/home.py); off: whenever the partner is nearer.",
    )
    unreachable_looks: int = Field(
        default=2, ge=1, description="Predictions in a row beyond reach that end the module."
    )
    line_share: float = Field(
        default=0.6, gt=0.0, lt=1.0, description="The baseline's trigger row, × image height."
    )


class TrapSelector(ModuleRunner[TrapConfig]):
    """One robot's trap module: looks, predictions, one trap."""

    modules = (Module.trap, Module.trap_fixed_line)
    family = Module.trap
    section = "trap"
    settings = TrapConfig
    follows: ClassVar[Codecs] = {
        TRAP_MODEL: TrapPredictor.from_bytes,
        MAPS_MODEL: ApproachMaps.from_bytes,
    }

    def setup(self, description: RobotDescription) -> None:
        self.frame_s = description.camera.period_s
        self.predictor: TrapPredictor | None = None
        self.phase = ""
        self.waited_s = 0.0
        self.unreachable = 0
        self.before: BallSighting | None = None
        self.trapped_v_px = 0.0
        """The ball's image row when the trap started."""
        self.home = Home(self.config.home_px)
        self.home_steps = 0
        self.maps: ApproachMaps | None = None
        self.specs = {p.name: p for p in description.primitives}

    def set_model(self, name: str, model: TrapPredictor | ApproachMaps) -> None:
        if isinstance(model, ApproachMaps):
            self.own, self.maps = model.own_body, model
        else:
            self.predictor = model

    def on_request(self, request: ModuleRequest, latest: VisionCues | None = None) -> list[Out]:
        """Start a trap module (anything else stops): the first look."""
        self.driver.cancel()
        self.module = None
        if request.module not in self.modules:
            return []
        learned = request.module == Module.trap
        if learned and (self.predictor is None or self.predictor.reach is None):
            self.module = request.module
            return [self._stop(Outcome.no_model, "no trap predictor yet")]
        self.module, self.phase = request.module, "look"
        self.waited_s, self.unreachable, self.before = 0.0, 0, None
        return [self._look()]

    def _look(self) -> Out:
        return self.driver.command(LOOK_PRIMITIVE, {"duration": self.config.period_s})

    def next(self, cues: VisionCues) -> list[Out]:
        """After a look: predict and trap, look again, or end; after the trap: hold."""
        now = BallSighting.from_cues(cues, self.frame_s)
        before, self.before = self.before, now
        if self.phase == "trap":
            self.phase, self.waited_s = "hold", 0.0
            return [self._look()]
        self.waited_s += self.config.period_s
        if self.phase == "hold":
            return self._hold(now, before)
        if now is None:
            if self.waited_s >= self.config.wait_s:
                return [self._stop(Outcome.ball_lost, out_of_view("ball"))]
            return [self._look()]
        if before is None:
            return [self._look()]
        if now.v_px - before.v_px < self.config.coming_px:
            if self.waited_s >= self.config.wait_s:
                return [self._stop(Outcome.ball_never_came, "the ball never came")]
            return self._home(cues) or [self._look()]
        if self.module == Module.trap_fixed_line:
            return self._fixed_line(now)
        return self._predicted(now, before, cues.stamp_s)

    def seen(self, cues: VisionCues) -> None:
        """Any frame of the robot's: the last of a command adds its steps to the home's tally."""
        last, maps = self.driver.last, self.maps
        ended = cues.last_of_command and last is not None and last.seq == cues.command_seq
        if ended and last is not None and maps is not None:
            self.home.moved(last, maps, self.specs)

    def _home(self, cues: VisionCues) -> list[Out]:
        """A back step while the partner stands nearer than at home and the robot's own steps
        brought it there (``home``, :class:`Home`)."""
        partner = self.partner_in(cues)
        own_steps = self.config.home_own_steps and self.module != Module.trap_fixed_line
        if not self.config.home or partner is None or not self.home.back_due(partner, own_steps):
            return []
        nearer = self.home.nearer_px(partner)
        assert self.home.at is not None
        self.home_steps += 1
        side = "left" if self.home_steps % 2 else "right"
        decision = SelectorDecision(
            robot=self.robot,
            module=self.module or self.family,
            values={
                "partner_v_px": float(partner[1]),
                "home_v_px": float(self.home.at[1]),
                "advance_px": self.home.advance_px,
            },
            chosen=f"back_step_{side}",
            params={"back": 1.0, "drift": 0.0},
            reason=f"home: the partner {nearer:.1f} px nearer than at the start",
        )
        return [decision, self.driver.command(decision.chosen, decision.params)]

    def _hold(self, now: BallSighting | None, before: BallSighting | None) -> list[Out]:
        """After the trap, until the ball lies still: where it lies ends the module."""
        if now is None:
            return [self._stop(Outcome.ball_lost, out_of_view("ball"))]
        moved = (
            np.inf if before is None else np.hypot(now.u_px - before.u_px, now.v_px - before.v_px)
        )
        if moved > self.config.still_px and self.waited_s < self.config.hold_s:
            return [self._look()]
        if now.v_px >= self.trapped_v_px:
            return [self._stop(Outcome.trapped, "trapped: the ball lies still at the feet")]
        return [self._stop(Outcome.unreachable, "the ball lies still beyond the feet")]

    def _predicted(self, now: BallSighting, before: BallSighting, t_s: float) -> list[Out]:
        predictor = self.predictor
        assert predictor is not None and predictor.reach is not None
        prediction = predictor.predict(TrapObservation(now, before))
        decision = TrapDecision(predictor.reach, self.config.lead_s, self.config.period_s)
        choice = decision.choose(prediction)
        logged = self._logged(prediction, t_s, "predict" if choice else "predict: unreachable")
        if choice is None:
            self.unreachable += 1
            if self.unreachable >= self.config.unreachable_looks:
                end = self._stop(Outcome.unreachable, "unreachable", values=logged.values)
                return [logged, end]
            return [logged, self._look()]
        self.unreachable = 0
        if not choice.start_now:
            return [logged, self._look()]
        return [logged, *self._trap(choice.primitive, choice.reach_m, logged.values, now)]

    def _fixed_line(self, now: BallSighting) -> list[Out]:
        if now.v_px < self.config.line_share * self.height_px:
            return [self._look()]
        foot = LEFT if now.u_px < self.width_px / 2.0 else RIGHT
        return self._trap(foot, 0.0, {"u_px": now.u_px, "v_px": now.v_px}, now)

    def _trap(
        self, primitive: str, reach_m: float, values: dict[str, float], ball: BallSighting
    ) -> list[Out]:
        self.phase, self.trapped_v_px = "trap", ball.v_px
        decision = SelectorDecision(
            robot=self.robot,
            module=self.module or self.family,
            candidates=[LEFT, RIGHT],
            values=values,
            chosen=primitive,
            params={"reach": reach_m},
            reason="trap",
        )
        return [decision, self.driver.command(primitive, {"reach": reach_m})]

    def _logged(self, prediction: Prediction, t_s: float, reason: str) -> SelectorDecision:
        """One prediction, as the decision log keeps it."""
        values = {
            "t_s": t_s,
            "arrival_u_px": prediction.arrival_u_px,
            "time_left_s": prediction.time_left_s,
        }
        return SelectorDecision(
            robot=self.robot, module=self.module or self.family, values=values, reason=reason
        )
