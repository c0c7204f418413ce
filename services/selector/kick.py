"""The selector's kick module (pass paper §3.2): look, kick at the pole, watch the ball roll.

Pure core, no I/O. On the cues of a short look, the foot on the ball's side of the image's
middle kicks, with the kick net's parameters for the ball's and the pole's image positions
(``kick``; ``kick_learn`` adds the net's exploration noise to the direction and draws the
swing at random over its range, seeded by the trial, so the net sees every pace;
``kick_partner`` aims at the partner's knees instead of the pole, as in the pass). The net is
asked for the ball to reach the target's image row ``pace_s`` after it starts rolling. Then the
robot stands and watches while the ball rolls, so the learner sees the whole trace; a pass
only for a second, since the partner may have it back before the trace would end. Baselines
share the look and the watch: ``kick_zero`` (the swing straight ahead, the middle of every
other parameter) and ``kick_geometric`` (the swing along the image direction from the ball to
the pole's base, no learning; ``kick_partner_geometric`` to the partner's knees).
"""

from __future__ import annotations

import math
from typing import ClassVar

import numpy as np
from pydantic import BaseModel, Field

from schemas.commands import PrimitiveSpec, RobotDescription
from schemas.cues import VisionCues
from schemas.learning import ModuleRequest, SelectorDecision
from schemas.modules import Module, Outcome
from services.models.approach_maps import ApproachMaps, scaled
from services.models.kick_net import KickNet, KickRanges
from services.models.names import KICK_MODEL, MAPS_MODEL
from services.perception.cues import ball_px
from services.runtime.model_follow import Codecs
from services.selector.module import LOOK_PRIMITIVE, ModuleRunner, Out, out_of_view

PARTNER_MODULES = (Module.kick_partner, Module.kick_partner_geometric)
"""The modules that aim at the partner instead of the pole (the pass)."""
LEARNED_MODULES = (Module.kick, Module.kick_learn, Module.kick_partner)
"""The modules that kick with the kick net's parameters."""
DIRECTION_PARAM = "hip_yaw"
"""The kick's parameter that sets the swing direction (the geometric baseline aims it)."""
PACE_PARAM = "swing"
"""The kick's parameter that sets how fast the ball leaves (``kick_learn`` draws it)."""


class KickConfig(BaseModel):
    """The kick module's timing."""

    look_s: float = Field(default=0.3, gt=0.0, description="The look before the kick.")
    watch_s: float = Field(
        default=4.0, gt=0.0, description="How long the robot watches the kicked ball roll."
    )
    pass_watch_s: float = Field(
        default=1.0,
        gt=0.0,
        description="How long it watches a pass (kick_partner) before it turns to receiving: "
        "the partner may trap the ball and kick it back within 5 s.",
    )
    pace_s: float = Field(
        default=2.0,
        gt=0.0,
        description="Seconds the kicked ball should take from its start to the target's image "
        "row: the pace (longer arrives slower).",
    )


def pole_base_px(cues: VisionCues) -> np.ndarray | None:
    """Where the largest pole blob meets the floor in the image (its bottom centre)."""
    pole = cues.blob("pole")
    if pole is None:
        return None
    x, y, width, height = pole.bbox_px
    return np.array([x + width / 2.0, float(y + height)])


class KickSelector(ModuleRunner[KickConfig]):
    """One robot's kick module: a look, one kick, a watch."""

    modules = (
        Module.kick,
        Module.kick_learn,
        Module.kick_zero,
        Module.kick_geometric,
        Module.kick_partner,
        Module.kick_partner_geometric,
    )
    family = Module.kick
    section = "kick"
    settings = KickConfig
    follows: ClassVar[Codecs] = {
        MAPS_MODEL: ApproachMaps.from_bytes,
        KICK_MODEL: KickNet.from_bytes,
    }

    def setup(self, description: RobotDescription) -> None:
        self.specs = {p.name: p for p in description.primitives if p.module == "kick"}
        self.ranges = KickRanges.of(list(self.specs.values()))
        self.net: KickNet | None = None
        self.phase = ""
        self.rng = np.random.default_rng(self.seed)
        self.kick: SelectorDecision | None = None

    def set_model(self, name: str, model: ApproachMaps | KickNet) -> None:
        if isinstance(model, ApproachMaps):
            self.own = model.own_body
        else:
            self.net = model

    def on_request(self, request: ModuleRequest, latest: VisionCues | None = None) -> list[Out]:
        """Start a kick module (anything else stops): a look first."""
        self.driver.cancel()
        self.module, self.kick = None, None
        if request.module not in self.modules:
            return []
        self.module, self.phase = request.module, "look"
        self.rng = np.random.default_rng([self.seed, request.trial])
        return [self.driver.command(LOOK_PRIMITIVE, {"duration": self.config.look_s})]

    def next(self, cues: VisionCues) -> list[Out]:
        """Kick after the look, watch after the kick, then report the kick."""
        if self.phase == "look":
            return self._kick(cues)
        if self.phase == "kick":
            self.phase = "watch"
            partner = self.module in PARTNER_MODULES
            duration = self.config.pass_watch_s if partner else self.config.watch_s
            return [self.driver.command(LOOK_PRIMITIVE, {"duration": duration})]
        kick = self.kick
        assert kick is not None
        self.module = None
        return [kick.model_copy(update={"reason": "kicked", "outcome": Outcome.kicked})]

    def _target(self, cues: VisionCues) -> np.ndarray | None:
        """What the kick aims at: the partner's knees for ``kick_partner``, else the pole."""
        if self.module in PARTNER_MODULES:
            return self.partner_in(cues)
        return pole_base_px(cues)

    def _kick(self, cues: VisionCues) -> list[Out]:
        ball, pole = ball_px(cues), self._target(cues)
        if ball is None:
            return [self._stop(Outcome.ball_lost, out_of_view("ball"))]
        if pole is None:
            if self.module in PARTNER_MODULES:
                return [self._stop(Outcome.partner_lost, out_of_view("partner"))]
            return [self._stop(Outcome.pole_lost, out_of_view("pole"))]
        foot = "left" if ball[0] < self.width_px / 2.0 else "right"
        spec = self.specs.get(f"kick_{foot}")
        if spec is None:
            return [self._stop(Outcome.no_primitive, f"no kick_{foot} primitive")]
        params = self._params(spec, ball, pole)
        self.phase = "kick"
        self.kick = SelectorDecision(
            robot=self.robot,
            module=self.module or self.family,
            candidates=[spec.name],
            values={"ball_x_px": float(ball[0]), "ball_y_px": float(ball[1])}
            | {"pole_x_px": float(pole[0]), "pole_y_px": float(pole[1])},
            chosen=spec.name,
            params=params,
            reason="kick",
        )
        return [self.kick, self.driver.command(spec.name, params)]

    def _params(self, spec: PrimitiveSpec, ball: np.ndarray, pole: np.ndarray) -> dict[str, float]:
        """The kick's parameters for the running module."""
        names = [p.name for p in spec.params]
        if self.module in LEARNED_MODULES:
            size = (self.width_px, self.height_px)
            net = self.net if self.net is not None else KickNet(size, self.ranges.names)
            a = net.params_for(ball, pole, self.config.pace_s)
            if self.module == Module.kick_learn:
                a = net.explore(a, self.rng)
                if PACE_PARAM in self.ranges.names:
                    a[self.ranges.names.index(PACE_PARAM)] = self.rng.uniform()
            return self.ranges.values(a, spec)
        a = np.full(len(spec.params), 0.5)
        if DIRECTION_PARAM in names:
            i = names.index(DIRECTION_PARAM)
            yaw = 0.0  # kick_zero: straight ahead
            if self.module in (Module.kick_geometric, Module.kick_partner_geometric):  # + left
                yaw = -math.atan2(pole[0] - ball[0], ball[1] - pole[1])
            a[i] = (yaw - spec.params[i].min) / (spec.params[i].max - spec.params[i].min)
        return scaled(spec, a)
