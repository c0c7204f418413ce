"""What the rally's report shows of the cameras: each robot's own camera at its first kick and
its first trap (with that frame's flow), and the sim's overview camera over the first round
trips (the video). The experimenter only watches these keys; no brain reads them."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from schemas.cues import VisionCues
from schemas.learning import SelectorDecision
from schemas.modules import timeline_row
from schemas.referee import OverviewImage
from schemas.sensors import CameraImage

SHOT_DELAY_S = {"kick": 0.4, "trap": 0.3}
"""How long after a kick or a trap decision its frame is taken: the foot and the ball move."""


@dataclass
class Shot:
    """One frame of a robot's camera and the cues the vision made of it."""

    stamp_s: float
    image: np.ndarray
    cues: VisionCues | None = None


@dataclass
class Views:
    """Collects the shots at each robot's first kick and trap, and the overview frames while
    ``recording``."""

    shots: dict[tuple[str, str], Shot] = field(default_factory=dict)
    overview: list[np.ndarray] = field(default_factory=list)
    recording: bool = True
    _due: dict[tuple[str, str], float] = field(default_factory=dict)
    _frames: dict[tuple[str, int], Shot] = field(default_factory=dict)

    def on_decision(self, decision: SelectorDecision) -> None:
        """A robot's first kick or trap: take the frame a moment later."""
        event = timeline_row(decision.module)
        starts = decision.chosen and decision.outcome is None
        if event in SHOT_DELAY_S and starts and (decision.robot, event) not in self._due:
            self._due[(decision.robot, event)] = decision.stamp_s + SHOT_DELAY_S[event]

    def wants_frames(self) -> bool:
        """A shot is due and not taken yet, or taken and waiting for its cues."""
        return any(due not in self.shots for due in self._due) or bool(self._frames)

    def on_camera(self, frame: CameraImage) -> None:
        """The first frame past a due time waits for its cues."""
        for (robot, event), due_s in self._due.items():
            wanted = robot == frame.robot and (robot, event) not in self.shots
            if wanted and frame.stamp_s >= due_s:
                shot = Shot(frame.stamp_s, frame.image)
                self.shots[(robot, event)] = shot
                self._frames[(robot, frame.frame_index)] = shot

    def on_cues(self, cues: VisionCues) -> None:
        shot = self._frames.pop((cues.robot, cues.frame_index), None)
        if shot is not None:
            shot.cues = cues

    def on_overview(self, frame: OverviewImage) -> None:
        if self.recording:
            self.overview.append(frame.image)
