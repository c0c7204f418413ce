"""The motion-sketch task as a ``gymnasium.Env``, so other RL algorithms can be plugged in.

Same sim (:class:`sim.core.SimCore`, layout ``sketch``) and same vision (:class:`VisionCore`)
as the services, in one process with no bus. An action is one of the robot's 25 wheel
primitives; the observation is what the qlearner perceives (target and obstacle position and
size, from :mod:`services.perception.percepts`), so a policy learned here sees what the robot sees.
Reward 1 and the end of the episode when the referee sees the robot touch the target; −1 and
the end at a collision with an obstacle; truncated after ``max_actions`` (60 s of sim time).
Starts are the evaluation's random pursuit starts (:func:`pursuit_start`), drawn from the seed.
"""

from __future__ import annotations

from typing import Any

import gymnasium
import numpy as np

from orchestrator.sketch.layout import PARKED, SPEC
from orchestrator.sketch.phases import pursuit_start
from orchestrator.sketch.processes import ROBOT, mobile_vision
from schemas.commands import PrimitiveCommand, PrimitiveStatus, SimFixture
from schemas.cues import VisionCues
from schemas.referee import RefereeEvent
from schemas.sensors import CameraImage
from services.models.motion_basis import MotionBasis
from services.perception.geometry import pinhole_focal_px
from services.perception.percepts import (
    Percept,
    PerceptConfig,
    obstacle_percept,
    target_percept,
)
from services.vision.core import VisionCore
from sim.core import SimCore


def _features(percept: Percept | None) -> list[float]:
    return (
        [0.0, 0.5, 0.0] if percept is None else [1.0, percept.x_frac, min(percept.size_frac, 1.0)]
    )


class SketchEnv(gymnasium.Env[np.ndarray, int]):
    """Target pursuit among obstacles for the one-eyed mobile robot."""

    metadata = {"render_modes": ["rgb_array"]}  # noqa: RUF012 (gymnasium's own attribute)

    def __init__(
        self,
        basis: MotionBasis | None = None,
        obstacles: bool = False,
        max_actions: int = 200,
        render_mode: str | None = None,
    ) -> None:
        self.core = SimCore(SPEC, seed=0, world_name="gym")
        self.description = self.core.description(ROBOT)
        self.actions = [p.name for p in self.description.primitives]
        self.action_space = gymnasium.spaces.Discrete(len(self.actions))  # type: ignore[assignment]
        self.observation_space = gymnasium.spaces.Box(0.0, 1.0, shape=(6,), dtype=np.float32)
        self.basis, self.obstacles, self.max_actions = basis, obstacles, max_actions
        self.render_mode = render_mode
        self.config = PerceptConfig()
        self.focal_px = pinhole_focal_px(self.description.camera)
        self.vision = VisionCore(self.description, mobile_vision())
        self._seq = 0
        self._taken = 0
        self._obstacle: Percept | None = None
        self._image: np.ndarray | None = None

    def _fixture(self, **fields: Any) -> None:
        self._seq += 1
        for _, message in self.core.fixture(SimFixture(seq=self._seq, **fields)):
            if isinstance(message, PrimitiveStatus):
                self.vision.on_status(message)

    def _act(self, action: int) -> tuple[VisionCues | None, set[str]]:
        """Run one primitive to its end; the cues of its last frame and the referee's events."""
        self._seq += 1
        name = self.actions[action]
        out = self.core.command(PrimitiveCommand(seq=self._seq, robot=ROBOT, primitive=name))
        events: set[str] = set()
        last: VisionCues | None = None
        while True:
            for _, message in out:
                if isinstance(message, PrimitiveStatus) and message.robot == ROBOT:
                    self.vision.on_status(message)
                    if message.command_seq == self._seq and message.state != "running":
                        return last, events
                elif isinstance(message, CameraImage) and message.robot == ROBOT:
                    self._image = message.image
                    last = self.vision.cues(message)
                elif isinstance(message, RefereeEvent) and message.robot == ROBOT:
                    events.add(message.kind)
            out = self.core.step()

    def _observe(self, cues: VisionCues | None, action: str) -> np.ndarray:
        if cues is None:
            return np.array(_features(None) * 2, dtype=np.float32)
        target = target_percept(
            cues, self.vision.width_px, self.vision.height_px, self.config, focal_px=self.focal_px
        )
        if self.basis is not None:
            expected = self.basis.expected_flow_px(action)
            self._obstacle = obstacle_percept(
                cues,
                expected,
                self.vision.width_px,
                self.config,
                self._obstacle,
                noise=self.basis.floor_noise(action),
            )
        return np.array(_features(target) + _features(self._obstacle), dtype=np.float32)

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        super().reset(seed=seed)
        start = pursuit_start(self.np_random, 1.0)
        for name, xy in PARKED.items():
            self._fixture(action="place_obstacle", target=name, x_m=xy[0], y_m=xy[1])
        x, y = start.robot_xy_m
        self._fixture(action="place_robot", target=ROBOT, x_m=x, y_m=y, yaw_rad=start.robot_yaw_rad)
        self.vision = VisionCore(self.description, self.vision.config)
        self._taken, self._obstacle = 0, None
        stop = self.actions.index("st_st")
        cues, _ = self._act(stop)
        cues, _ = self._act(stop)
        return self._observe(cues, "st_st"), {"start_xy_m": start.robot_xy_m}

    def step(self, action: int) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        if not self.action_space.contains(action):
            raise ValueError(f"action {action!r} is not in {self.action_space}")
        cues, events = self._act(int(action))
        self._taken += 1
        touched = "target_touch" in events
        collided = "collision" in events
        reward = 1.0 if touched else (-1.0 if collided else 0.0)
        obs = self._observe(cues, self.actions[int(action)])
        truncated = self._taken >= self.max_actions
        return obs, reward, touched or collided, truncated, {"events": sorted(events)}

    def render(self) -> np.ndarray | None:
        return self._image

    def close(self) -> None:
        self.core.close()
