"""The selector's search modules: find the ball (``search``) or the partner
(``search_partner``) lost from view, or step back from a ball the approach cannot settle
(``back_off``: ``back_off_steps`` back steps, then ``backed off``).

Pure core, no I/O. A ball lost at the robot's feet lies below its camera's view, so the ball's
search first steps back; then either search turns in place (a curve step with no stride)
towards the side its target was last seen on, looking after every step, until the target is
seen (``found``) or ``max_turns`` turns have gone by (``search: not found``). The partner is
its knees, the robot's own left out (``own_px``, from its approach maps).
"""

from __future__ import annotations

import numpy as np
from pydantic import BaseModel, Field

from schemas.commands import RobotDescription
from schemas.cues import VisionCues
from schemas.learning import ModuleRequest
from services.perception.cues import PARTNER_LABELS, ball_px, receiver_px
from services.runtime.action_driver import ActionDriver
from services.selector.module import LOOK_PRIMITIVE, ModuleRunner, Out

SEARCH_MODULES = ("search", "search_partner", "back_off")


class SearchConfig(BaseModel):
    """How far the search goes."""

    max_turns: int = Field(default=12, ge=1, description="Turns in place before giving up.")
    look_s: float = Field(default=0.2, gt=0.0, description="The first look, before moving.")
    back_off_steps: int = Field(default=2, ge=1, description="Back steps of a back-off.")


class SearchSelector(ModuleRunner):
    """One robot's search: a look, a back step, then turns until the ball is in view."""

    family = "search"

    def __init__(
        self,
        description: RobotDescription,
        config: SearchConfig | None = None,
        driver: ActionDriver | None = None,
    ) -> None:
        super().__init__(description, driver)
        self.config = config or SearchConfig()
        self.moves = 0
        self.side = {"search": "left", "search_partner": "left"}
        """The side each target was last seen on: its search turns that way."""
        self.own_px = np.zeros((0, 2))
        """Where the robot sees its own knees (its approach maps')."""

    def _target(self, module: str, cues: VisionCues) -> np.ndarray | None:
        if module == "search":
            return ball_px(cues)
        return receiver_px(cues, PARTNER_LABELS, self.height_px, self.own_px)

    def seen(self, cues: VisionCues) -> None:
        """Any frame of the robot's: where the ball and the partner were last seen."""
        for module in ("search", "search_partner"):
            target = self._target(module, cues)
            if target is not None:
                self.side[module] = "left" if target[0] < self.width_px / 2.0 else "right"

    def on_request(self, request: ModuleRequest) -> list[Out]:
        """Start a search (anything else stops): a look first."""
        self.driver.cancel()
        self.module = None
        if request.module not in SEARCH_MODULES:
            return []
        self.module, self.moves = request.module, 0
        return [self.driver.command(LOOK_PRIMITIVE, {"duration": self.config.look_s})]

    def next(self, cues: VisionCues) -> list[Out]:
        """Found, or the next move: for the ball a back step first, then turns."""
        module = self.module or "search"
        if module == "back_off":
            return self._back_off()
        if self._target(module, cues) is not None:
            return [self._stop("found")]
        if self.moves >= self.config.max_turns + (module == "search"):
            return [self._stop("search: not found")]
        self.moves += 1
        side = self.side[module]
        if module == "search" and self.moves == 1:
            return [self.driver.command(f"back_step_{side}", {"back": 1.0, "drift": 0.0})]
        return [self.driver.command(f"curve_walk_{side}", {"stride": 0.0, "turn": 1.0})]

    def _back_off(self) -> list[Out]:
        if self.moves >= self.config.back_off_steps:
            return [self._stop("backed off")]
        self.moves += 1
        return [
            self.driver.command(f"back_step_{self.side['search']}", {"back": 1.0, "drift": 0.0})
        ]
