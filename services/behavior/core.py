"""The module selector of the face-to-face pass (pass paper §2, Fig. 15): one robot's state
machine over its modules.

Pure core, no I/O. It asks the selector for one module at a time (``ModuleRequest``) and moves
on when the selector logs the module's end (a decision with an ``outcome``), by the table in
:mod:`services.behavior.transitions`, keeping an eye on the ball in its own view. What the paper
leaves open, decided:

- **Who kicks first**: the robot named ``first_kicker``; the other starts receiving.
- **approach → kick → receive**: a robot in position kicks at its partner (``kick_partner``),
  then turns to receiving; a receiver that trapped the ball approaches it and kicks back.
- **While the partner has the ball**: receive, which watches in 0.3 s looks and traps once the
  ball comes; a receive that ends without a trap (the ball not coming, out of reach) starts
  again.
- **A loose ball** (one that stopped out of reach of both): the two behaviors talk
  (:mod:`services.behavior.team`). Each says on every frame its role and, once the ball has lain
  still in its view for ``still_s``, its cost to reach it (steps of its own approach maps); a
  robot already going for a ball keeps it, else the cheaper goes, ties to the first kicker.
  Both judge the same words, so they agree on every slot; a robot going for a ball its partner
  owns turns back to receiving, and a module that would lead it to the ball (a search that
  found it, a trap, a back-off) leads it to receiving instead while the partner has the ball.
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

``modules`` picks the module set (:data:`schemas.modules.MODULE_SETS`): the learned modules or
the hand-set baseline (no learned maps: the
proportional approach, the kick aimed by the image bearing, the trap at a fixed line).
"""

from __future__ import annotations

import logging
from dataclasses import dataclass

import numpy as np
from pydantic import BaseModel, Field

from schemas.cues import VisionCues
from schemas.learning import (
    BehaviorSeen,
    BehaviorState,
    ModuleRequest,
    SelectorDecision,
    TeamMessage,
)
from schemas.modules import MODULE_SETS, Module, ModuleSet, Role
from services.behavior.team import TeamTalk
from services.behavior.transitions import TRANSITIONS, Then
from services.models.approach_maps import ApproachMaps
from services.perception.cues import ball_px

Out = ModuleRequest | BehaviorState | BehaviorSeen | TeamMessage
log = logging.getLogger("visuomotor.behavior")


class BehaviorConfig(BaseModel):
    """The state machine's choices (see the module's docstring)."""

    first_kicker: str = Field(default="hoap1", description="The robot that kicks first.")
    partner: str = Field(
        default="", description="The partner whose team talk it hears; none: it plays alone."
    )
    modules: ModuleSet = Field(
        default=ModuleSet.learned, description="The learned modules or the hand-set baseline."
    )
    still_s: float = Field(default=3.0, gt=0.0, description="A ball this still is fetched.")
    still_px: float = Field(default=2.0, gt=0.0, description="Motion below this is still.")
    team_slot_s: float = Field(
        default=0.5, gt=0.0, description="Sim time between two judgements of who goes."
    )
    team_lag_s: float = Field(
        default=0.25,
        gt=0.1,
        description="A slot is judged this long after it: more than a camera period, so the "
        "partner has a frame past it whatever the sim was waiting on.",
    )
    team_switch_steps: float = Field(
        default=2.0,
        ge=0.0,
        description="A ball a robot is going for goes to its partner when the partner sees it "
        "this many steps nearer.",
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
        self.role: Role | None = None
        self.module = ""
        self.trial = 0
        self.retries = 0
        self.resume = Role.approach
        """The role a running search or back-off resumes once it ends well."""
        self.asked_s = 0.0
        self.still = _Still()
        cfg = self.config
        self.team = TeamTalk(
            robot, cfg.partner, cfg.team_slot_s, cfg.team_lag_s, cfg.team_switch_steps
        )
        self.maps: ApproachMaps | None = None
        """The robot's approach maps: its cost to reach a ball."""
        self.cost_steps: float | None = None
        """Its word's cost at the last frame (:meth:`_track`)."""
        self.owner: str | None = None
        """Who goes for the ball at the last slot judged."""

    def set_maps(self, maps: ApproachMaps) -> None:
        self.maps = maps

    def start(self, now_s: float = 0.0) -> list[Out]:
        """The first module: the first kicker approaches, the other receives."""
        first = self.robot == self.config.first_kicker
        why = "kicks first" if first else "the partner kicks first"
        return self._ask(Role.approach if first else Role.receive, why, now_s)

    def stop(self) -> list[Out]:
        """Stop the running module and the machine."""
        if not self.module:
            return []
        self.module, self.role = "", None
        state = BehaviorState(robot=self.robot, module="", state="stopped", reason="stop")
        return [state, ModuleRequest(robot=self.robot, module=Module.stop, trial=self.trial + 1)]

    def _ask(self, role: Role, reason: str, now_s: float) -> list[Out]:
        module = self.roles[role]
        if module != self.module:  # asked again, a still ball keeps its clock
            self.still = _Still()
        self.role, self.module, self.asked_s = role, module, now_s
        self.trial += 1
        state = BehaviorState(robot=self.robot, module=module, state=module, reason=reason)
        limit = self.config.approach_max_steps if role == Role.approach else 0
        request = ModuleRequest(robot=self.robot, module=module, trial=self.trial, max_steps=limit)
        return [state, request]

    def on_decision(self, decision: SelectorDecision, now_s: float = 0.0) -> list[Out]:
        """The end of the running module decides the next one (:data:`TRANSITIONS`); anything
        else is ignored."""
        role = self.role
        if decision.robot != self.robot or decision.module != self.module or role is None:
            return []
        if decision.outcome is None:
            return []
        then = TRANSITIONS.get((role, decision.outcome))
        if then is None:
            log.warning("%s: no transition for %s ending %s", self.robot, role, decision.outcome)
            return []
        return self._follow(then, decision.reason, now_s)

    def _follow(self, then: Then, reason: str, now_s: float) -> list[Out]:
        """Ask for what ``then`` says, counting retries."""
        if then.retry is not None:
            if self.retries >= self.config.retries:
                return self._follow(then.retry, reason, now_s)
            self.retries += 1
        if then.settle:
            self.retries = 0
        why = then.why.format(module=self.module, reason=reason)
        role = self.resume if then.role is None else then.role
        if role == Role.approach and self.owner is not None and self.owner != self.robot:
            role, why = Role.receive, f"the partner goes for the ball ({why})"
        if then.resume is not None:
            self.resume = then.resume
        return self._ask(role, why, now_s)

    @property
    def going(self) -> bool:
        """It goes for the ball: approaching it, kicking it, backing off from it, or searching
        for the ball it was approaching (ownership stays with it through these). A kick's ball
        lies still at the kicker's feet for seconds before a slow swing meets it, while the
        kicker's own still clock starts again with the kick: not going, the kicker would lose
        the ball to a partner that had watched it lie still throughout."""
        searching = self.role in (Role.search, Role.search_partner, Role.back_off)
        at_it = self.role in (Role.approach, Role.kick)
        return at_it or (searching and self.resume == Role.approach)

    def ready(self, cues: VisionCues) -> bool:
        """Whether ``cues`` can be weighed now: the partner has said what the slot due at it
        needs (:meth:`TeamTalk.ready`); the service holds the frame until then."""
        return cues.robot != self.robot or not self.module or self.team.ready(cues.stamp_s)

    def on_team(self, message: TeamMessage) -> None:
        """The partner's word."""
        self.team.said(message)

    def on_cues(self, cues: VisionCues) -> list[Out]:
        """A ball lying still is tracked and, when the talk gives it to this robot, fetched; a
        silent module is asked for again. Then its word to the partner, and a command's last
        frame, weighed, is acknowledged."""
        if cues.robot != self.robot:
            return []
        out = self._weigh(cues)
        told = TeamMessage(
            robot=self.robot,
            stamp_s=cues.stamp_s,
            role=self.role,
            going=self.going,
            ball_cost_steps=self.cost_steps,
        )
        self.team.said(told)
        out.append(told)
        if cues.last_of_command:
            seq = cues.command_seq
            out.append(BehaviorSeen(robot=self.robot, command_seq=seq, trial=self.trial))
        return out

    def _weigh(self, cues: VisionCues) -> list[Out]:
        if not self.module:
            return []
        now = cues.stamp_s
        self._track(cues)
        if now - self.asked_s > self.config.module_timeout_s:
            assert self.role is not None  # a module runs
            return self._ask(self.role, "no end logged: asked again", now)
        if self.team.due(now) is None:
            return []
        goes = self.owner = self.team.judge(now, self.config.first_kicker)
        if goes == self.robot and self.role == Role.receive and self.cost_steps is not None:
            if self.team.partner_going:  # handed over at this slot: it turns back first
                return []
            return self._ask(Role.approach, "the ball lies still and is mine", now)
        if goes == self.config.partner and self.going:
            return self._ask(Role.receive, "the partner goes for the ball", now)
        return []

    def _track(self, cues: VisionCues) -> None:
        """How long the ball has lain still in view, and the word's cost: to the ball wherever
        it is while going for it, else once it has lain still for ``still_s``."""
        ball = ball_px(cues)
        self.cost_steps = None
        if ball is None:
            self.still = _Still()
            return
        here = (float(ball[0]), float(ball[1]))
        moved = max(abs(here[0] - self.still.at_px[0]), abs(here[1] - self.still.at_px[1]))
        if self.still.since_s < 0.0 or moved > self.config.still_px:
            self.still = _Still(cues.stamp_s, here)
        lain = cues.stamp_s - self.still.since_s >= self.config.still_s
        if self.going or lain:
            self.cost_steps = self._cost(ball)

    def _cost(self, ball: np.ndarray) -> float | None:
        """Steps of the robot's own maps from the ball to its nearest kicking position."""
        maps = self.maps
        if maps is None or not len(maps.kick_targets_px):
            return None
        targets = maps.kick_targets_px
        target = targets[np.argmin(np.linalg.norm(targets - ball, axis=1))]
        return maps.steps_to(ball, target)
