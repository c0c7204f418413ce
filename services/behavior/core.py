"""The module selector of the face-to-face pass (pass paper §2, Fig. 15): one robot's state
machine over its modules.

Pure core, no I/O. It asks the selector for one module at a time (``ModuleRequest``) and moves
on when the selector logs the module's end (a decision without a chosen primitive, or the kick's
``kicked``), keeping an eye on the ball in its own view. What the paper leaves open, decided:

- **Who kicks first**: the robot named ``first_kicker``; the other starts receiving.
- **approach → kick → receive**: a robot in position kicks at its partner (``kick_partner``),
  then turns to receiving; a receiver that trapped the ball approaches it and kicks back.
- **While the partner has the ball**: receive, which watches in 0.3 s looks and traps once the
  ball comes; a receive that ends without a trap (the ball not coming, out of reach) starts
  again.
- **A ball that stopped out of reach of both**: a receiver that sees the ball lie still for
  ``still_s`` in the near part of its view (below ``near_row_share`` of the image height) goes
  for it.
- **A lost ball**: the approach module searches by turning; one that ends without the ball
  is asked again, up to ``retries`` times, then the robot receives.
- **Timeouts**: a module that logs no end within ``module_timeout_s`` of sim time is asked for
  again (a lost request).
"""

from __future__ import annotations

from dataclasses import dataclass

from pydantic import BaseModel, Field

from schemas.cues import VisionCues
from schemas.learning import BehaviorState, ModuleRequest, SelectorDecision
from services.perception.cues import ball_px

APPROACH, KICK, RECEIVE = "approach", "kick_partner", "trap"
Out = ModuleRequest | BehaviorState


class BehaviorConfig(BaseModel):
    """The state machine's choices (see the module's docstring)."""

    first_kicker: str = Field(default="hoap1", description="The robot that kicks first.")
    still_s: float = Field(default=3.0, gt=0.0, description="A ball this still is fetched.")
    still_px: float = Field(default=2.0, gt=0.0, description="Motion below this is still.")
    near_row_share: float = Field(
        default=0.45, gt=0.0, lt=1.0, description="A still ball below this row is fetched."
    )
    retries: int = Field(default=3, ge=0, description="Approaches again after a lost ball.")
    module_timeout_s: float = Field(
        default=60.0, gt=0.0, description="Sim seconds before a silent module is asked again."
    )


@dataclass
class _Still:
    """How long the ball has lain still in view, and where."""

    since_s: float = -1.0
    at_px: tuple[float, float] = (0.0, 0.0)


class PassBehavior:
    """One robot's module state machine."""

    def __init__(self, robot: str, height_px: int, config: BehaviorConfig | None = None) -> None:
        self.robot, self.height_px = robot, height_px
        self.config = config or BehaviorConfig()
        self.module = ""
        self.trial = 0
        self.retries = 0
        self.asked_s = 0.0
        self.still = _Still()

    def start(self, now_s: float = 0.0) -> list[Out]:
        """The first module: the first kicker approaches, the other receives."""
        first = self.robot == self.config.first_kicker
        why = "kicks first" if first else "the partner kicks first"
        return self._ask(APPROACH if first else RECEIVE, why, now_s)

    def stop(self) -> list[Out]:
        """Stop the running module and the machine."""
        if not self.module:
            return []
        self.module = ""
        state = BehaviorState(robot=self.robot, module="", state="stopped", reason="stop")
        return [state, ModuleRequest(robot=self.robot, module="stop", trial=self.trial + 1)]

    def _ask(self, module: str, reason: str, now_s: float) -> list[Out]:
        self.module, self.asked_s = module, now_s
        self.trial += 1
        self.still = _Still()
        state = BehaviorState(robot=self.robot, module=module, state=module, reason=reason)
        request = ModuleRequest(robot=self.robot, module=module, trial=self.trial)
        return [state, request]

    def on_decision(self, decision: SelectorDecision, now_s: float = 0.0) -> list[Out]:
        """The end of the running module decides the next one; anything else is ignored."""
        if decision.robot != self.robot or decision.module != self.module:
            return []
        if self.module == KICK:
            if decision.reason == "kicked":
                self.retries = 0
                return self._ask(RECEIVE, "kicked: the partner has the ball", now_s)
            if decision.chosen:
                return []
            return self._ask(APPROACH, f"kick stopped ({decision.reason})", now_s)
        if decision.chosen or decision.reason.startswith("predict"):
            return []
        if self.module == APPROACH:
            if decision.reason.startswith("arrived"):
                self.retries = 0
                return self._ask(KICK, "in position", now_s)
            if self.retries < self.config.retries:
                self.retries += 1
                return self._ask(APPROACH, f"again ({decision.reason})", now_s)
            self.retries = 0
            return self._ask(RECEIVE, f"gave up ({decision.reason})", now_s)
        if decision.reason == "trapped":
            return self._ask(APPROACH, "trapped: the ball is mine", now_s)
        return self._ask(RECEIVE, f"again ({decision.reason})", now_s)

    def on_cues(self, cues: VisionCues) -> list[Out]:
        """While receiving, a ball lying still near enough is fetched; a silent module is asked
        for again."""
        if cues.robot != self.robot or not self.module:
            return []
        now = cues.stamp_s
        if now - self.asked_s > self.config.module_timeout_s:
            return self._ask(self.module, "no end logged: asked again", now)
        if self.module != RECEIVE:
            return []
        ball = ball_px(cues)
        if ball is None:
            self.still = _Still()
            return []
        here = (float(ball[0]), float(ball[1]))
        moved = max(abs(here[0] - self.still.at_px[0]), abs(here[1] - self.still.at_px[1]))
        if self.still.since_s < 0.0 or moved > self.config.still_px:
            self.still = _Still(now, here)
            return []
        near = here[1] >= self.config.near_row_share * self.height_px
        if near and now - self.still.since_s >= self.config.still_s:
            return self._ask(APPROACH, "the ball lies still within reach of a walk", now)
        return []
