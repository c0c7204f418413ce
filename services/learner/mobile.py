"""The mobile robot's stage 1 (motion-sketch paper §3.1): wander, keep each action's floor flow.

Pure core: task requests, statuses and cues in; commands and, at the end, the fitted
:class:`MotionBasis` (to store) and the episode's report out. Each sample is the flow of the
action's last frame pair (both frames taken while the action runs at speed), so it matches
what a brain later sees when it decides.
"""

from __future__ import annotations

from collections import defaultdict

import numpy as np

from schemas.commands import PrimitiveCommand, PrimitiveStatus, RobotDescription
from schemas.cues import VisionCues
from schemas.tasks import TaskReport, TaskRequest
from services.models.motion_basis import MotionBasis, fit_basis, lmeds_mean, with_floor_noise
from services.models.names import BASIS_MODEL
from services.runtime.action_driver import ActionDriver, Finished
from services.runtime.outputs import Output, Stored


class WanderLearner:
    """Random actions until every action has ``max_actions / 25`` samples, then SVD."""

    def __init__(self, description: RobotDescription) -> None:
        self.actions = [p.name for p in description.primitives if p.module == "drive"]
        if not self.actions:
            raise ValueError(f"{description.robot} has no drive primitives")
        self.driver = ActionDriver(description.robot)
        self.samples: dict[str, list[np.ndarray]] = defaultdict(list)
        self.request: TaskRequest | None = None
        self.rng = np.random.default_rng(0)
        self.done = 0
        self.centers_px: np.ndarray | None = None

    def on_task(self, request: TaskRequest) -> list[Output]:
        """A wander request starts stage 1 from scratch; anything else stops it."""
        self.driver.cancel()
        if request.task != "wander":
            self.request = None
            return []
        self.request, self.done = request, 0
        self.samples.clear()
        self.rng = np.random.default_rng(request.seed)
        return [self._next()]

    def _next(self) -> PrimitiveCommand:
        return self.driver.command(self.actions[int(self.rng.integers(len(self.actions)))])

    def on_status(self, status: PrimitiveStatus) -> list[Output]:
        return self._step(self.driver.on_status(status))

    def on_cues(self, cues: VisionCues) -> list[Output]:
        return self._step(self.driver.on_cues(cues))

    def _step(self, finished: Finished | None) -> list[Output]:
        request = self.request
        if finished is None or request is None:
            return []
        if finished.cues is not None and finished.status.state == "done":
            self.samples[finished.primitive].append(np.asarray(finished.cues.flow_px))
            self.centers_px = np.asarray(finished.cues.flow_centers_px)
        self.done += 1
        if request.max_actions and self.done >= request.max_actions:
            self.request = None
            return self._learned(request, self.basis())
        return [self._next()]

    def _learned(self, request: TaskRequest, basis: MotionBasis) -> list[Output]:
        """The basis to store, then the report that stage 1 is done."""
        metrics = {"K": float(basis.k), "E_K_px": float(basis.error_px[basis.k - 1])}
        report = TaskReport(
            robot=self.driver.robot,
            task="wander",
            episode=request.episode,
            actions=self.done,
            finished=True,
            reason=f"basis K={basis.k}",
            metrics=metrics,
            attempt=request.attempt,
        )
        return [Stored(BASIS_MODEL, basis.to_bytes(), metrics=metrics), report]

    def basis(self) -> MotionBasis:
        """LMedS mean per action, then the SVD and each action's floor noise about its
        reconstruction; an action never tried has zero flow."""
        if self.centers_px is None:
            raise RuntimeError("no cues yet: the basis needs at least one finished action")
        shape = next(iter(self.samples.values()))[0].shape
        means = [
            lmeds_mean(np.array(self.samples[a])) if self.samples[a] else np.zeros(shape)
            for a in self.actions
        ]
        basis = fit_basis(self.actions, np.array(means), self.centers_px)
        return with_floor_noise(basis, {a: np.array(v) for a, v in self.samples.items()})
