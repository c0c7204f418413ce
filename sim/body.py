"""A robot loaded from its spec: joint access, sensors (joints, foot FSRs, tilt) and its camera.

Firmware reads and drives its body only through this class; the sim core reads the sensors for
proprioception and the ground truth for the referee.
"""

from __future__ import annotations

import math
import os
import tempfile
from collections.abc import Mapping

import numpy as np
import pybullet as pb

from sim.lens import Lens, Warp
from sim.spec import CameraSpec, FootSpec, RobotSpec
from sim.urdf import to_urdf

#: Position gain acts per physics step, so it is rescaled with the timestep.
POSITION_GAIN_TIME_S = 0.016


def rotation(quaternion_xyzw: tuple[float, ...] | list[float]) -> np.ndarray:
    """3×3 rotation matrix of a pybullet quaternion."""
    return np.array(pb.getMatrixFromQuaternion(quaternion_xyzw)).reshape(3, 3)


def rpy_matrix(rpy_rad: tuple[float, float, float]) -> np.ndarray:
    """Rotation of URDF roll-pitch-yaw angles (fixed axes x, y, z)."""
    return rotation(pb.getQuaternionFromEuler(rpy_rad))


class Camera:
    """A camera of a spec: renders pinhole views with pybullet and warps them to the lens."""

    def __init__(self, spec: CameraSpec) -> None:
        self.spec = spec
        self.lens = Lens(spec.lens, spec.fov_deg, spec.width_px, spec.height_px)
        self.warp = Warp(self.lens, spec.render_scale, spec.render_views)
        self._projections = [
            pb.computeProjectionMatrix(*view.frustum(spec.near_m), spec.near_m, spec.far_m)
            for view in self.warp.views
        ]

    def render(
        self, client: int, eye_in_world_m: np.ndarray, world_from_camera: np.ndarray
    ) -> np.ndarray:
        """H×W×3 uint8 image seen from ``eye`` with axes x forward, y left, z up (columns)."""
        # The lens's frame (x right, y down, z forward) in the world.
        world_from_lens = np.column_stack(
            [-world_from_camera[:, 1], -world_from_camera[:, 2], world_from_camera[:, 0]]
        )
        renders = []
        for view, projection in zip(self.warp.views, self._projections, strict=True):
            world_from_view = world_from_lens @ view.camera_from_view
            forward, up = world_from_view[:, 2], -world_from_view[:, 1]
            view_matrix = pb.computeViewMatrix(
                eye_in_world_m.tolist(), (eye_in_world_m + forward).tolist(), up.tolist()
            )
            _, _, rgba, _, _ = pb.getCameraImage(
                view.width_px,
                view.height_px,
                view_matrix,
                projection,
                renderer=pb.ER_TINY_RENDERER,
                flags=pb.ER_NO_SEGMENTATION_MASK,
                shadow=0,
                physicsClientId=client,
            )
            renders.append(
                np.asarray(rgba, dtype=np.uint8).reshape(view.height_px, view.width_px, 4)
            )
        return self.warp.apply(renders)


class Body:
    """A robot in the world, built from its spec (generated URDF, inertia from the file)."""

    def __init__(
        self,
        client: int,
        spec: RobotSpec,
        physics_dt_s: float,
        xy_m: tuple[float, float] = (0.0, 0.0),
        yaw_rad: float = 0.0,
    ) -> None:
        self.client = client
        self.spec = spec
        self.physics_dt_s = physics_dt_s
        fd, path = tempfile.mkstemp(suffix=".urdf", prefix=f"{spec.name}-")
        try:
            with os.fdopen(fd, "w") as file:
                file.write(to_urdf(spec))
            self.id = pb.loadURDF(
                path, [0.0, 0.0, 1.0], flags=pb.URDF_USE_INERTIA_FROM_FILE, physicsClientId=client
            )
        finally:
            os.unlink(path)
        self.link_index: dict[str, int] = {spec.root.name: -1}
        self.joint_index: dict[str, int] = {}
        for j in range(pb.getNumJoints(self.id, physicsClientId=client)):
            info = pb.getJointInfo(self.id, j, physicsClientId=client)
            self.joint_index[info[1].decode()] = j
            self.link_index[info[12].decode()] = j
        self.actuated = [self.joint_index[j.name] for j in spec.actuated_joints]
        self._torque_n_m = [j.max_torque_n_m or 0.0 for j in spec.actuated_joints]
        self._speed_rad_s = [j.max_velocity_rad_s or 0.0 for j in spec.actuated_joints]
        # Release pybullet's default velocity motors; firmware sets its own targets.
        pb.setJointMotorControlArray(
            self.id,
            self.actuated,
            pb.VELOCITY_CONTROL,
            forces=[0.0] * len(self.actuated),
            physicsClientId=client,
        )
        local = pb.getDynamicsInfo(self.id, -1, physicsClientId=client)[3:5]
        self._inertial_from_link = pb.invertTransform(local[0], local[1])
        self.camera = Camera(spec.camera)
        self._camera_link = self.link_index[spec.camera.link]
        self._camera_from_link = (np.array(spec.camera.xyz_m), rpy_matrix(spec.camera.rpy_rad))
        self.feet: list[tuple[FootSpec, int]] = [(f, self.link_index[f.link]) for f in spec.feet]
        self.initial_joint_angles_rad = np.zeros(len(self.actuated))
        self.place(xy_m, yaw_rad)
        self.height_m = self._aabb_height_m()

    # --- pose -------------------------------------------------------------------------
    def place(self, xy_m: tuple[float, float], yaw_rad: float) -> None:
        """Put the body upright at (x, y, yaw) with its lowest point on the floor, at rest."""
        joints = self.initial_joint_angles_rad
        for index, angle in zip(self.actuated, joints, strict=True):
            pb.resetJointState(self.id, index, float(angle), 0.0, physicsClientId=self.client)
        orn = pb.getQuaternionFromEuler((0.0, 0.0, yaw_rad))
        pb.resetBasePositionAndOrientation(
            self.id, [xy_m[0], xy_m[1], 1.0], orn, physicsClientId=self.client
        )
        lowest = self._aabb()[0][2]
        pb.resetBasePositionAndOrientation(
            self.id, [xy_m[0], xy_m[1], 1.0 - lowest + 1e-4], orn, physicsClientId=self.client
        )
        pb.resetBaseVelocity(self.id, [0, 0, 0], [0, 0, 0], physicsClientId=self.client)

    def _aabb(self) -> tuple[np.ndarray, np.ndarray]:
        boxes = [
            pb.getAABB(self.id, link, physicsClientId=self.client)
            for link in [-1, *range(pb.getNumJoints(self.id, physicsClientId=self.client))]
        ]
        lows = np.array([b[0] for b in boxes])
        highs = np.array([b[1] for b in boxes])
        return lows.min(axis=0), highs.max(axis=0)

    def _aabb_height_m(self) -> float:
        low, high = self._aabb()
        return float(high[2] - low[2])

    def base_pose(self) -> tuple[np.ndarray, np.ndarray]:
        """Root link's centre of mass position (world) and its rotation matrix."""
        pos, orn = pb.getBasePositionAndOrientation(self.id, physicsClientId=self.client)
        return np.array(pos), rotation(orn)

    def yaw_rad(self) -> float:
        """Heading of the root link's x axis in the world."""
        _, world_from_base = self.base_pose()
        return math.atan2(world_from_base[1, 0], world_from_base[0, 0])

    def tilt_rad(self) -> float:
        """Angle between the root link's z axis and the world's vertical."""
        _, world_from_base = self.base_pose()
        return math.acos(max(-1.0, min(1.0, float(world_from_base[2, 2]))))

    def roll_pitch_rad(self) -> tuple[float, float]:
        """Roll and pitch of the root link (what an IMU gives)."""
        _, orn = pb.getBasePositionAndOrientation(self.id, physicsClientId=self.client)
        roll, pitch, _ = pb.getEulerFromQuaternion(orn)
        return roll, pitch

    def link_frame(self, link: int) -> tuple[np.ndarray, np.ndarray]:
        """World position and rotation of a link's URDF frame (root: -1)."""
        if link == -1:
            pos, orn = pb.getBasePositionAndOrientation(self.id, physicsClientId=self.client)
            pos, orn = pb.multiplyTransforms(pos, orn, *self._inertial_from_link)
        else:
            state = pb.getLinkState(
                self.id, link, computeForwardKinematics=True, physicsClientId=self.client
            )
            pos, orn = state[4], state[5]
        return np.array(pos), rotation(orn)

    def fallen(self) -> bool:
        """True when the root link tilts past the spec's fall limit."""
        return self.tilt_rad() > self.spec.fall_tilt_rad

    # --- joints -----------------------------------------------------------------------
    def joint_state(self) -> tuple[np.ndarray, np.ndarray]:
        """Angles and velocities of the actuated joints, spec order."""
        states = pb.getJointStates(self.id, self.actuated, physicsClientId=self.client)
        return np.array([s[0] for s in states]), np.array([s[1] for s in states])

    def command_positions(self, targets_rad: np.ndarray) -> None:
        """Position targets for every actuated joint (spec order), within torque and speed."""
        gain = self.physics_dt_s / POSITION_GAIN_TIME_S
        for i, index in enumerate(self.actuated):
            pb.setJointMotorControl2(
                self.id,
                index,
                pb.POSITION_CONTROL,
                targetPosition=float(targets_rad[i]),
                force=self._torque_n_m[i],
                maxVelocity=self._speed_rad_s[i],
                positionGain=gain,
                velocityGain=1.0,
                physicsClientId=self.client,
            )

    def command_velocities(self, speeds_rad_s: Mapping[str, float]) -> None:
        """Velocity targets for the named joints, clipped to their speed limits."""
        for name, speed in speeds_rad_s.items():
            i = self.actuated.index(self.joint_index[name])
            limit = self._speed_rad_s[i]
            pb.setJointMotorControl2(
                self.id,
                self.actuated[i],
                pb.VELOCITY_CONTROL,
                targetVelocity=max(-limit, min(limit, speed)),
                force=self._torque_n_m[i],
                physicsClientId=self.client,
            )

    # --- sensors ----------------------------------------------------------------------
    def foot_sensors(self) -> tuple[np.ndarray, np.ndarray]:
        """Per foot, the 4 FSR forces (N, spec order) and the centre of pressure they give."""
        forces = np.zeros((len(self.feet), 4))
        cops = np.zeros((len(self.feet), 2))
        for k, (foot, link) in enumerate(self.feet):
            contacts = pb.getContactPoints(
                bodyA=self.id, linkIndexA=link, physicsClientId=self.client
            )
            contacts = [c for c in contacts if c[2] != self.id]
            if not contacts:
                continue
            origin, world_from_foot = self.link_frame(link)
            points = np.array(foot.sensors_xy_m)
            low, high = points.min(axis=0), points.max(axis=0)
            at = np.array([c[5] for c in contacts])
            normal_n = np.array([c[9] for c in contacts])
            # Bilinear shares of each contact (rows) among the 4 sensors (columns).
            local = ((at - origin) @ world_from_foot)[:, :2]
            st = np.clip((local - low) / (high - low), 0.0, 1.0)
            share = np.where(points[None, :, :] == high, st[:, None, :], 1.0 - st[:, None, :])
            forces[k] = normal_n @ share.prod(axis=2)
            total = forces[k].sum()
            if total > 1e-9:
                cops[k] = forces[k] @ points / total
        return forces, cops

    def camera_pose(self) -> tuple[np.ndarray, np.ndarray]:
        """The camera's eye and its axes (x forward, y left, z up) in the world."""
        origin, world_from_link = self.link_frame(self._camera_link)
        offset, link_from_camera = self._camera_from_link
        return origin + world_from_link @ offset, world_from_link @ link_from_camera

    def camera_image(self) -> np.ndarray:
        """What the robot's camera sees now, through its lens."""
        eye, world_from_camera = self.camera_pose()
        return self.camera.render(self.client, eye, world_from_camera)
