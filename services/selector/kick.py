"""The selector's kick module (pass paper §3.2): look, kick at the pole, watch the ball roll.

Pure core, no I/O. On the cues of a short look, the foot on the ball's side of the image's
middle kicks, with the kick net's parameters for the ball's and the pole's image positions
(``kick``; ``kick_learn`` adds the net's exploration noise, seeded by the trial;
``kick_partner`` aims at the partner's knees instead of the pole, as in the pass). Then the
robot stands and watches while the ball rolls, so the learner sees the whole trace. Baselines
share the look and the watch: ``kick_zero`` (the swing straight ahead, the middle of every
other parameter) and ``kick_geometric`` (the swing along the image direction from the ball to
the pole's base, no learning; ``kick_partner_geometric`` to the partner's knees).
"""

from __future__ import annotations

import math

import numpy as np
from pydantic import BaseModel, Field

from schemas.commands import PrimitiveSpec, RobotDescription
from schemas.cues import VisionCues
from schemas.learning import ModuleRequest, SelectorDecision, out_of_view
from services.models.approach_maps import scaled
from services.models.kick_net import KickNet, KickRanges
from services.perception.cues import PARTNER_LABELS, ball_px, receiver_px
from services.runtime.action_driver import ActionDriver
from services.selector.module import LOOK_PRIMITIVE, ModuleRunner, Out

KICK_MODULES = (
    "kick",
    "kick_learn",
    "kick_zero",
    "kick_geometric",
    "kick_partner",
    "kick_partner_geometric",
)
PARTNER_MODULES = ("kick_partner", "kick_partner_geometric")
"""The modules that aim at the partner instead of the pole (the pass)."""
DIRECTION_PARAM = "hip_yaw"
"""The kick's parameter that sets the swing direction (the geometric baseline aims it)."""


class KickConfig(BaseModel):
    """The kick module's timing and its random seed."""

    look_s: float = Field(default=0.3, gt=0.0, description="The look before the kick.")
    watch_s: float = Field(
        default=4.0, gt=0.0, description="How long the robot watches the kicked ball roll."
    )
    seed: int = Field(default=0, ge=0, description="Seeds the exploration, with the trial.")


def pole_base_px(cues: VisionCues) -> np.ndarray | None:
    """Where the largest pole blob meets the floor in the image (its bottom centre)."""
    pole = cues.blob("pole")
    if pole is None:
        return None
    x, y, width, height = pole.bbox_px
    return np.array([x + width / 2.0, float(y + height)])


class KickSelector(ModuleRunner):
    """One robot's kick module: a look, one kick, a watch."""

    family = "kick"

    def __init__(
        self,
        description: RobotDescription,
        config: KickConfig | None = None,
        driver: ActionDriver | None = None,
    ) -> None:
        super().__init__(description, driver)
        self.config = config or KickConfig()
        self.specs = {p.name: p for p in description.primitives if p.module == "kick"}
        self.ranges = KickRanges.of(list(self.specs.values()))
        self.net: KickNet | None = None
        self.phase = ""
        self.rng = np.random.default_rng(self.config.seed)
        self.kick: SelectorDecision | None = None
        self.own_px = np.zeros((0, 2))
        """Where the robot sees its own knees (its approach maps'), not the partner's."""

    def set_net(self, net: KickNet) -> None:
        self.net = net

    def on_request(self, request: ModuleRequest) -> list[Out]:
        """Start a kick module (anything else stops): a look first."""
        self.driver.cancel()
        self.module, self.kick = None, None
        if request.module not in KICK_MODULES:
            return []
        self.module, self.phase = request.module, "look"
        self.rng = np.random.default_rng([self.config.seed, request.trial])
        return [self.driver.command(LOOK_PRIMITIVE, {"duration": self.config.look_s})]

    def next(self, cues: VisionCues) -> list[Out]:
        """Kick after the look, watch after the kick, then report the kick."""
        if self.phase == "look":
            return self._kick(cues)
        if self.phase == "kick":
            self.phase = "watch"
            return [self.driver.command(LOOK_PRIMITIVE, {"duration": self.config.watch_s})]
        kick = self.kick
        assert kick is not None
        self.module = None
        return [kick.model_copy(update={"reason": "kicked"})]

    def _target(self, cues: VisionCues) -> np.ndarray | None:
        """What the kick aims at: the partner's knees for ``kick_partner``, else the pole."""
        if self.module in PARTNER_MODULES:
            return receiver_px(cues, PARTNER_LABELS, self.height_px, self.own_px)
        return pole_base_px(cues)

    def _kick(self, cues: VisionCues) -> list[Out]:
        ball, pole = ball_px(cues), self._target(cues)
        if ball is None:
            return [self._stop(out_of_view("ball"))]
        if pole is None:
            target = "partner" if self.module in PARTNER_MODULES else "pole"
            return [self._stop(out_of_view(target))]
        foot = "left" if ball[0] < self.width_px / 2.0 else "right"
        spec = self.specs.get(f"kick_{foot}")
        if spec is None:
            return [self._stop(f"no kick_{foot} primitive")]
        params = self._params(spec, ball, pole)
        self.phase = "kick"
        self.kick = SelectorDecision(
            robot=self.robot,
            module=self.module or "kick",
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
        if self.module in ("kick", "kick_learn", "kick_partner"):
            size = (self.width_px, self.height_px)
            net = self.net if self.net is not None else KickNet(size, self.ranges.names)
            a = net.params_for(ball, pole)
            a = net.explore(a, self.rng) if self.module == "kick_learn" else a
            return self.ranges.values(a, spec)
        a = np.full(len(spec.params), 0.5)
        if DIRECTION_PARAM in names:
            i = names.index(DIRECTION_PARAM)
            yaw = 0.0  # kick_zero: straight ahead
            if self.module in ("kick_geometric", "kick_partner_geometric"):  # + to the left
                yaw = -math.atan2(pole[0] - ball[0], ball[1] - pole[1])
            a[i] = (yaw - spec.params[i].min) / (spec.params[i].max - spec.params[i].min)
        return scaled(spec, a)
