"""Ground truth for metrics and tests: poses of everything, and contact events as they begin.

Only the sim's referee keys carry this (contract 1); no brain reads them.
"""

from __future__ import annotations

import math

import numpy as np
import pybullet as pb

from schemas.referee import BodyPose
from sim.body import Body
from sim.world import World


def _pose(client: int, name: str, body_id: int) -> BodyPose:
    pos, orn = pb.getBasePositionAndOrientation(body_id, physicsClientId=client)
    matrix = pb.getMatrixFromQuaternion(orn)
    tilt = math.acos(max(-1.0, min(1.0, matrix[8])))
    return BodyPose(
        name=name,
        x_m=pos[0],
        y_m=pos[1],
        z_m=pos[2],
        yaw_rad=math.atan2(matrix[3], matrix[0]),
        tilt_rad=tilt,
    )


class Referee:
    """Reads the world's ground truth; reports contacts (robot–ball, –target, –obstacle)."""

    def __init__(self, world: World, bodies: dict[str, Body]) -> None:
        self.world = world
        self.bodies = bodies
        self._touching: set[tuple[str, str]] = set()
        self._things: dict[int, tuple[str, str]] = {}
        if world.ball_id is not None:
            self._things[world.ball_id] = ("ball_touch", "ball")
        if world.target_id is not None:
            self._things[world.target_id] = ("target_touch", "target")
        for name, obstacle in world.obstacles.items():
            self._things[obstacle.id] = ("collision", name)
        for i, pole in enumerate(world.pole_ids):
            self._things[pole] = ("collision", f"pole{i}")
        for robot, body in bodies.items():
            self._things[body.id] = ("collision", robot)

    def poses(self) -> list[BodyPose]:
        """Every robot's root pose and each of its feet (``<robot>/<foot link>``: the sole's
        centre), then the ball, the target and the obstacles."""
        c = self.world.client
        poses = [_pose(c, robot, body.id) for robot, body in self.bodies.items()]
        for robot, body in self.bodies.items():
            for foot, link in body.feet:
                position, rotation = body.link_frame(link)
                xs, ys = zip(*foot.sensors_xy_m, strict=True)
                sole = np.array([np.mean(xs), np.mean(ys), foot.sole_z_m])
                x, y, z = position + np.asarray(rotation).reshape(3, 3) @ sole
                yaw = math.atan2(rotation[1][0], rotation[0][0])
                name = f"{robot}/{foot.name}_foot"
                poses.append(
                    BodyPose(name=name, x_m=float(x), y_m=float(y), z_m=float(z), yaw_rad=yaw)
                )
        if self.world.ball_id is not None:
            poses.append(_pose(c, "ball", self.world.ball_id))
        if self.world.target_id is not None:
            poses.append(_pose(c, "target", self.world.target_id))
        poses.extend(_pose(c, n, o.id) for n, o in self.world.obstacles.items())
        return poses

    def ball_velocity_m_s(self) -> tuple[float, float]:
        """The ball's velocity on the floor (zero when there is no ball)."""
        if self.world.ball_id is None:
            return (0.0, 0.0)
        linear, _ = pb.getBaseVelocity(self.world.ball_id, physicsClientId=self.world.client)
        return (linear[0], linear[1])

    def new_contacts(self) -> list[tuple[str, str, str]]:
        """(kind, robot, thing) for every contact that began since the last call."""
        now: set[tuple[str, str]] = set()
        for robot, body in self.bodies.items():
            for contact in pb.getContactPoints(bodyA=body.id, physicsClientId=self.world.client):
                other = contact[2]
                if other in self._things and other != body.id:
                    now.add((robot, self._things[other][1]))
        begun = sorted(now - self._touching)
        self._touching = now
        kinds = {thing: kind for kind, thing in self._things.values()}
        return [(kinds[thing], robot, thing) for robot, thing in begun]
