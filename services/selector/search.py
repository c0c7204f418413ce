"""The selector's search modules: find the ball (``search``) or the partner
(``search_partner``) lost from view, or step back from a ball the approach cannot settle
(``back_off``: ``back_off_steps`` back steps, then ``backed off``).

Pure core, no I/O. A ball lost at the robot's feet lies below its camera's view, so the ball's
search first steps back; then either search turns in place (a curve step with no stride)
towards the side its target was last seen on, looking after every step, until the target is
seen (``found``) or ``max_turns`` turns have gone by (``search: not found``). The partner is
its knees, the robot's own legs left out (``own``, from its approach maps).
"""

from __future__ import annotations

from typing import ClassVar

import numpy as np
from pydantic import BaseModel, Field

from schemas.commands import RobotDescription
from schemas.cues import VisionCues
from schemas.learning import ModuleRequest
from schemas.modules import Module, Outcome
from services.models.approach_maps import ApproachMaps
from services.models.names import MAPS_MODEL
from services.perception.cues import ball_px
from services.runtime.model_follow import Codecs
from services.selector.module import LOOK_PRIMITIVE, ModuleRunner, Out

TARGETS = (Module.search, Module.search_partner)
"""The searches, each for its target: the ball, the partner."""


class SearchConfig(BaseModel):
    """How far the search goes."""

    max_turns: int = Field(default=12, ge=1, description="Turns in place before giving up.")
    look_s: float = Field(default=0.2, gt=0.0, description="The first look, before moving.")
    back_off_steps: int = Field(default=2, ge=1, description="Back steps of a back-off.")


class SearchSelector(ModuleRunner[SearchConfig]):
    """One robot's search: a look, a back step, then turns until the ball is in view."""

    modules = (*TARGETS, Module.back_off)
    family = Module.search
    section = "search"
    settings = SearchConfig
    follows: ClassVar[Codecs] = {MAPS_MODEL: ApproachMaps.from_bytes}

    def setup(self, description: RobotDescription) -> None:
        self.moves = 0
        self.side = dict.fromkeys(TARGETS, "left")
        """The side each target was last seen on: its search turns that way."""

    def set_model(self, name: str, model: ApproachMaps) -> None:
        self.own = model.own_body

    def _target(self, module: Module, cues: VisionCues) -> np.ndarray | None:
        if module == Module.search:
            return ball_px(cues)
        return self.partner_in(cues)

    def seen(self, cues: VisionCues) -> None:
        """Any frame of the robot's: where the ball and the partner were last seen."""
        for module in TARGETS:
            target = self._target(module, cues)
            if target is not None:
                self.side[module] = "left" if target[0] < self.width_px / 2.0 else "right"

    def on_request(self, request: ModuleRequest, latest: VisionCues | None = None) -> list[Out]:
        """Start a search (anything else stops): a look first."""
        self.driver.cancel()
        self.module = None
        if request.module not in self.modules:
            return []
        self.module, self.moves = request.module, 0
        return [self.driver.command(LOOK_PRIMITIVE, {"duration": self.config.look_s})]

    def next(self, cues: VisionCues) -> list[Out]:
        """Found, or the next move: for the ball a back step first, then turns."""
        module = self.module or self.family
        if module == Module.back_off:
            return self._back_off()
        if self._target(module, cues) is not None:
            return [self._stop(Outcome.found, "found")]
        if self.moves >= self.config.max_turns + (module == Module.search):
            return [self._stop(Outcome.not_found, "search: not found")]
        self.moves += 1
        side = self.side[module]
        if module == Module.search and self.moves == 1:
            return [self.driver.command(f"back_step_{side}", {"back": 1.0, "drift": 0.0})]
        return [self.driver.command(f"curve_walk_{side}", {"stride": 0.0, "turn": 1.0})]

    def _back_off(self) -> list[Out]:
        if self.moves >= self.config.back_off_steps:
            return [self._stop(Outcome.backed_off, "backed off")]
        self.moves += 1
        side = self.side[Module.search]
        return [self.driver.command(f"back_step_{side}", {"back": 1.0, "drift": 0.0})]
