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
- **A ball that stopped out of reach of both**: the nearer robot, as it sees it, goes for
  it. A receiver that sees the ball lie still for ``still_s`` takes it for its own when it lies
  nearer to it than to the partner in its view: below the partner's knees by more than
  ``mine_share`` of the rows from the knees to the image's bottom (rows shrink with distance:
  the halfway point lies about a quarter of the way down). With the partner out of view, a
  ball below ``near_row_share`` of the image height is its own.
- **A lost ball**: a module that ends with the ball out of view asks for the search (a back
  step, then turns in place); a found ball resumes what was running, one not found turns the
  robot to receiving. A kick with the partner out of view asks for the partner's search
  (turns), then approaches again. An approach is asked to end after ``approach_max_steps``
  steps; one that ends so (a ball it pushes on at its feet) backs off (two back steps) and
  starts again. An
  approach that ends otherwise is asked again, up to ``retries`` times, then the robot
  receives.
- **Timeouts**: a module that logs no end within ``module_timeout_s`` of sim time is asked for
  again (a lost request).
- **Lockstep**: it weighs the last frame of every command of its robot and then says so
  (``BehaviorSeen``, with its newest request's trial); the selector chooses the next primitive
  only then, so a request asked on any frame takes effect at the end of the primitive it came
  in, whatever the bus's timing.

``modules`` picks the learned modules or the hand-set baseline (no learned maps: the
proportional approach, the kick aimed by the image bearing, the trap at a fixed line).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal, NamedTuple

from pydantic import BaseModel, Field

from schemas.cues import VisionCues
from schemas.learning import (
    NO_ARRIVAL,
    BehaviorSeen,
    BehaviorState,
    ModuleRequest,
    SelectorDecision,
    out_of_view,
)
from services.perception.cues import PARTNER_LABELS, ball_px, receiver_blobs_px

Out = ModuleRequest | BehaviorState | BehaviorSeen
SEARCH, SEARCH_PARTNER, BACK_OFF = "search", "search_partner", "back_off"
LOST, PARTNER_LOST = out_of_view("ball"), out_of_view("partner")
"""How the modules end with the ball, or the partner, out of view."""


class Modules(NamedTuple):
    """The selector's module for each role of the pass."""

    approach: str
    kick: str
    receive: str


MODULE_SETS = {
    "learned": Modules("approach", "kick_partner", "trap"),
    "hand_set": Modules("approach_proportional", "kick_partner_geometric", "trap_fixed_line"),
}


class BehaviorConfig(BaseModel):
    """The state machine's choices (see the module's docstring)."""

    first_kicker: str = Field(default="hoap1", description="The robot that kicks first.")
    modules: Literal["learned", "hand_set"] = Field(
        default="learned", description="The learned modules or the hand-set baseline."
    )
    still_s: float = Field(default=3.0, gt=0.0, description="A ball this still is fetched.")
    still_px: float = Field(default=2.0, gt=0.0, description="Motion below this is still.")
    near_row_share: float = Field(
        default=0.45,
        gt=0.0,
        lt=1.0,
        description="With the partner out of view, a still ball below this row is fetched.",
    )
    mine_share: float = Field(
        default=0.28,
        gt=0.0,
        lt=1.0,
        description="A still ball this share of the rows below the partner's knees is fetched "
        "(the midpoint to a partner 1 m away lies at 0.25 and 0.30 of them in hoap1's and "
        "hoap2's view: benchmarks/pass_fetch_rows.py).",
    )
    retries: int = Field(default=3, ge=0, description="Approaches again after a lost ball.")
    approach_max_steps: int = Field(
        default=20, ge=1, description="Steps of one approach before it backs off and retries."
    )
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
        self.roles = MODULE_SETS[self.config.modules]
        self.module = ""
        self.trial = 0
        self.retries = 0
        self.resume = ""
        """The module a running search resumes once the ball is found."""
        self.asked_s = 0.0
        self.still = _Still()

    def start(self, now_s: float = 0.0) -> list[Out]:
        """The first module: the first kicker approaches, the other receives."""
        first = self.robot == self.config.first_kicker
        why = "kicks first" if first else "the partner kicks first"
        return self._ask(self.roles.approach if first else self.roles.receive, why, now_s)

    def stop(self) -> list[Out]:
        """Stop the running module and the machine."""
        if not self.module:
            return []
        self.module = ""
        state = BehaviorState(robot=self.robot, module="", state="stopped", reason="stop")
        return [state, ModuleRequest(robot=self.robot, module="stop", trial=self.trial + 1)]

    def _ask(self, module: str, reason: str, now_s: float) -> list[Out]:
        if module != self.module:  # asked again, a still ball keeps its clock
            self.still = _Still()
        self.module, self.asked_s = module, now_s
        self.trial += 1
        state = BehaviorState(robot=self.robot, module=module, state=module, reason=reason)
        limit = self.config.approach_max_steps if module == self.roles.approach else 0
        request = ModuleRequest(robot=self.robot, module=module, trial=self.trial, max_steps=limit)
        return [state, request]

    def on_decision(self, decision: SelectorDecision, now_s: float = 0.0) -> list[Out]:
        """The end of the running module decides the next one; anything else is ignored."""
        if decision.robot != self.robot or decision.module != self.module:
            return []
        roles, reason = self.roles, decision.reason
        if self.module == roles.kick:
            return self._after_kick(decision, now_s)
        if decision.chosen or reason.startswith("predict"):
            return []
        if reason == LOST and self.module in (roles.approach, roles.receive):
            return self._search(
                SEARCH, self.module, f"{self.module}: the ball is out of view", now_s
            )
        if self.module == BACK_OFF:
            return self._ask(self.resume, f"then again ({reason})", now_s)
        if self.module in (SEARCH, SEARCH_PARTNER):
            if reason == "found":
                return self._ask(self.resume, "found the ball", now_s)
            return self._ask(roles.receive, f"gave up ({reason})", now_s)
        if self.module == roles.approach:
            return self._after_approach(reason, now_s)
        if reason == "trapped":
            return self._ask(roles.approach, "trapped: the ball is mine", now_s)
        return self._ask(roles.receive, f"again ({reason})", now_s)

    def _search(self, module: str, resume: str, reason: str, now_s: float) -> list[Out]:
        """Ask a search (or a back-off) that resumes ``resume`` when it ends well."""
        self.resume = resume
        return self._ask(module, reason, now_s)

    def _after_kick(self, decision: SelectorDecision, now_s: float) -> list[Out]:
        roles = self.roles
        if decision.reason == "kicked":
            self.retries = 0
            return self._ask(roles.receive, "kicked: the partner has the ball", now_s)
        if decision.chosen:
            return []
        why = f"kick stopped ({decision.reason})"
        lost = {LOST: SEARCH, PARTNER_LOST: SEARCH_PARTNER}.get(decision.reason)
        if lost:
            return self._search(lost, roles.approach, why, now_s)
        return self._ask(roles.approach, why, now_s)

    def _after_approach(self, reason: str, now_s: float) -> list[Out]:
        roles = self.roles
        if reason.startswith("arrived"):
            self.retries = 0
            return self._ask(roles.kick, "in position", now_s)
        if reason.startswith(NO_ARRIVAL):
            return self._search(BACK_OFF, roles.approach, reason, now_s)
        if self.retries < self.config.retries:
            self.retries += 1
            return self._ask(roles.approach, f"again ({reason})", now_s)
        self.retries = 0
        return self._ask(roles.receive, f"gave up ({reason})", now_s)

    def _mine(self, cues: VisionCues, ball_row_px: float) -> bool:
        """Whether a still ball at this image row lies nearer to this robot than its partner."""
        knees = receiver_blobs_px(cues, PARTNER_LABELS, self.height_px)  # own knees lie lower
        if not knees:
            return ball_row_px >= self.config.near_row_share * self.height_px
        partner_row = min(y for _, y in knees)
        return ball_row_px >= partner_row + self.config.mine_share * (self.height_px - partner_row)

    def on_cues(self, cues: VisionCues) -> list[Out]:
        """While receiving, a ball lying still near enough is fetched; a silent module is asked
        for again. A command's last frame, weighed, is acknowledged."""
        if cues.robot != self.robot:
            return []
        out = self._weigh(cues)
        if cues.last_of_command:
            seq = cues.command_seq
            out.append(BehaviorSeen(robot=self.robot, command_seq=seq, trial=self.trial))
        return out

    def _weigh(self, cues: VisionCues) -> list[Out]:
        if not self.module:
            return []
        now = cues.stamp_s
        if now - self.asked_s > self.config.module_timeout_s:
            return self._ask(self.module, "no end logged: asked again", now)
        if self.module != self.roles.receive:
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
        if self._mine(cues, here[1]) and now - self.still.since_s >= self.config.still_s:
            return self._ask(self.roles.approach, "the ball lies still within reach of a walk", now)
        return []
