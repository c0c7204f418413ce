"""Home distance in the pass: the robot that came nearer its partner is the one that steps back.

Pure core, no I/O. The home is where the robot first saw its partner's knees while receiving:
their image row is the distance to keep. Each fetched ball brings the robots closer, and a
pass kicked from a few tenths of a metre cannot be trapped, so a receiver steps back while
the partner's knees lie more than ``home_px`` lower than at home. Which robot steps back
decides where the pair goes: if the one whose balls come to it backed off whenever the one who
fetches came near, the pair would walk across the field into a wall. So a robot steps back
only as far as its own steps brought it nearer: each of its own primitives adds the row flow
its forward nets predict for a floor point where the partner stood at home (the robot's own
efference copy, no ground truth); a back step takes it off again.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from schemas.commands import PrimitiveCommand, PrimitiveSpec
from services.models.approach_maps import ApproachMaps, unscaled


class Home:
    """The partner's knees at home and how far the robot's own steps have brought it nearer."""

    def __init__(self, home_px: float) -> None:
        self.home_px = home_px
        self.at: np.ndarray | None = None
        """The partner's knees' image position at the first sight of them."""
        self.advance_px = 0.0
        """The row flow of the partner's home point over the robot's own steps since then."""
        self._counted = 0

    def nearer_px(self, partner_px: np.ndarray) -> float:
        """How much lower in the image than at home the partner's knees lie (home set here)."""
        if self.at is None:
            self.at = np.asarray(partner_px, dtype=np.float64).copy()
        return float(partner_px[1] - self.at[1])

    def back_due(self, partner_px: np.ndarray, own_steps: bool = True) -> bool:
        """Whether to step back: the partner more than ``home_px`` nearer than at home, and
        (``own_steps``) the robot's own steps more than ``home_px`` of that (else whoever
        moved: a robot without forward nets)."""
        nearer = self.nearer_px(partner_px)
        mine = self.advance_px if own_steps else nearer
        return min(nearer, mine) > self.home_px

    def moved(
        self, command: PrimitiveCommand, maps: ApproachMaps, specs: Mapping[str, PrimitiveSpec]
    ) -> None:
        """A primitive of the robot's ended: add the row flow its forward net predicts at the
        partner's home point (each command once; primitives without a net add nothing)."""
        if self.at is None or command.seq <= self._counted:
            return
        self._counted = command.seq
        spec = specs.get(command.primitive)
        if spec is None or command.primitive not in maps.learned:
            return
        a = unscaled(spec, command.params)
        self.advance_px += float(maps.predict_flow_px(command.primitive, self.at, a)[0, 1])
