"""The field: textured floor and walls, the ball, poles, obstacles (some moving) and a target.

Everything is built from primitive shapes (meshes make the CPU renderer ~10× slower). The
floor and wall texture is random noise from the seed, because block matching needs texture;
it is kept grey and unsaturated so that the coloured objects (orange ball, yellow knees, white
poles, blue target, red obstacles) stand out. A world layout is a TOML file in
``sim/worlds/`` (:class:`WorldSpec`).
"""

from __future__ import annotations

import functools
import math
import os
import tempfile
import tomllib
from pathlib import Path
from typing import Annotated

import cv2
import numpy as np
import pybullet as pb
from pydantic import AfterValidator, BaseModel, ConfigDict, Field, ValidationError

from sim.spec import COLOURS, SpecError

WORLDS_DIR = Path(__file__).parent / "worlds"
GRAVITY_M_S2 = 9.81


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)


def _known_colour(name: str) -> str:
    if name not in COLOURS:
        raise ValueError(f"unknown colour {name!r}; use one of {sorted(COLOURS)}")
    return name


#: A colour name of :data:`sim.spec.COLOURS`; each object's default is one the vision
#: detects as that object (``services/vision/colour.py``).
Colour = Annotated[str, AfterValidator(_known_colour)]


class FieldSpec(_Strict):
    """The floor and its walls."""

    size_m: tuple[float, float] = (6.0, 4.0)
    wall_height_m: float = Field(default=1.0, gt=0.0)
    lateral_friction: float = Field(default=1.0, ge=0.0)
    texture_px: int = Field(default=2048, ge=16, le=4096)
    texture_blob_px: float = Field(
        default=1.0, gt=0.0, description="Blur of the finest noise octave (texels)."
    )


class BallSpec(_Strict):
    """The orange ball and its rolling resistance."""

    xy_m: tuple[float, float] = (0.5, 0.0)
    radius_m: float = Field(default=0.04, gt=0.0)
    color: Colour = "orange"
    mass_kg: float = Field(default=0.06, gt=0.0)
    roll_decel_m_s2: float = Field(
        default=0.25,
        gt=0.0,
        description="Deceleration of a free roll; 0.25 makes a 1 m/s kick roll 2 m.",
    )
    lateral_friction: float = Field(default=0.8, ge=0.0)


class PoleSpec(_Strict):
    """A green pole (the paper's 10 cm 'poll' the kicker aims at; green is the vision's pole)."""

    xy_m: tuple[float, float]
    width_m: float = Field(default=0.1, gt=0.0)
    height_m: float = Field(default=0.6, gt=0.0)
    color: Colour = "green"


class ObstacleSpec(_Strict):
    """A box obstacle; with a speed it moves back and forth along its heading."""

    name: str = Field(min_length=1)
    xy_m: tuple[float, float]
    size_m: tuple[float, float, float] = (0.2, 0.2, 0.3)
    color: Colour = "red"
    heading_rad: float = 0.0
    speed_m_s: float = Field(default=0.0, ge=0.0)
    travel_m: float = Field(default=1.0, ge=0.0)


class TargetSpec(_Strict):
    """The mobile robot's target: a blue cylinder."""

    xy_m: tuple[float, float]
    radius_m: float = Field(default=0.08, gt=0.0)
    height_m: float = Field(default=0.3, gt=0.0)
    color: Colour = "blue"


class PlacementSpec(_Strict):
    """Where a robot starts."""

    name: str = Field(min_length=1, pattern=r"^[A-Za-z0-9_\-.]+$")
    spec: str = Field(description="Spec name in sim/robots/ or a path.")
    xy_m: tuple[float, float] = (0.0, 0.0)
    yaw_rad: float = 0.0


class WorldSpec(_Strict):
    """A world layout."""

    name: str
    field: FieldSpec = FieldSpec()
    ball: BallSpec | None = None
    poles: tuple[PoleSpec, ...] = ()
    obstacles: tuple[ObstacleSpec, ...] = ()
    target: TargetSpec | None = None
    robots: tuple[PlacementSpec, ...] = ()


def load_world(name_or_path: str | Path) -> WorldSpec:
    """A layout by name (``sim/worlds/<name>.toml``) or path."""
    path = Path(name_or_path)
    if path.suffix != ".toml" and not path.exists():
        path = WORLDS_DIR / f"{name_or_path}.toml"
    try:
        return WorldSpec.model_validate(tomllib.loads(path.read_text()))
    except FileNotFoundError:
        known = sorted(p.stem for p in WORLDS_DIR.glob("*.toml"))
        raise SpecError(f"no world {str(name_or_path)!r} (known: {known})") from None
    except (tomllib.TOMLDecodeError, ValidationError) as exc:
        raise SpecError(f"{path}: {exc}") from None


@functools.lru_cache(maxsize=8)
def noise_texture(seed: int, size_px: int, blob_px: float) -> np.ndarray:
    """Seeded grey, low-saturation noise (RGB uint8) with blobs at several scales.

    Octaves from ``blob_px`` up to 8× that give a camera texture to lock onto both close to the
    floor (a mobile robot's camera) and far away (a humanoid's).
    """
    rng = np.random.default_rng(seed)
    grey = np.zeros((size_px, size_px), dtype=np.float32)
    for octave in range(4):
        noise = rng.random((size_px, size_px)).astype(np.float32)
        layer = cv2.GaussianBlur(noise, (0, 0), blob_px * 2**octave)
        grey += (layer - layer.mean()) / max(float(layer.std()), 1e-6)
    grey = np.clip(0.5 + grey / (2.0 * float(np.abs(grey).max())) * 1.6, 0.0, 1.0)
    tint = np.array([1.0, 0.97, 0.92], dtype=np.float32)
    rgb = np.clip((45.0 + 130.0 * grey)[..., None] * tint, 0, 255).astype(np.uint8)
    rgb.flags.writeable = False  # shared by the cache
    return rgb


class MovingObstacle:
    """A kinematic box that shuttles along its heading at constant speed."""

    def __init__(self, body_id: int, spec: ObstacleSpec) -> None:
        self.id = body_id
        self.spec = spec
        self.origin_xy_m = np.array(spec.xy_m)
        self.heading_rad = spec.heading_rad
        self.speed_m_s = spec.speed_m_s
        self.travel_m = spec.travel_m
        self.elapsed_s = 0.0

    def xy_at(self, elapsed_s: float) -> np.ndarray:
        """Position after ``elapsed_s`` of shuttling (a triangle wave along the heading)."""
        if self.speed_m_s <= 0.0 or self.travel_m <= 0.0:
            return self.origin_xy_m
        period = 2.0 * self.travel_m
        s = (self.speed_m_s * elapsed_s) % period
        along = s if s <= self.travel_m else period - s
        direction = np.array([math.cos(self.heading_rad), math.sin(self.heading_rad)])
        return self.origin_xy_m + along * direction


class World:
    """The pybullet scene of a :class:`WorldSpec` (robots are added by the sim core)."""

    def __init__(self, client: int, spec: WorldSpec, seed: int) -> None:
        self.client = client
        self.spec = spec
        self.seed = seed
        self.floor_id = self._build_field()
        self.ball_id = self._build_ball() if spec.ball else None
        self.pole_ids = [self._build_pole(p) for p in spec.poles]
        self.obstacles = {
            o.name: MovingObstacle(self._build_obstacle(o), o) for o in spec.obstacles
        }
        self.target_id = self._build_target(spec.target) if spec.target else None

    # --- building ---------------------------------------------------------------------
    def _texture(self, salt: int, size_px: int) -> int:
        rgb = noise_texture(self.seed * 7919 + salt, size_px, self.spec.field.texture_blob_px)
        with tempfile.TemporaryDirectory(prefix="vm-texture-") as folder:
            path = os.path.join(folder, "texture.bmp")  # BMP: fast to write and to load
            cv2.imwrite(path, cv2.cvtColor(rgb, cv2.COLOR_RGB2BGR))
            texture: int = pb.loadTexture(path, physicsClientId=self.client)
        return texture

    def _box(
        self,
        half_m: tuple[float, float, float],
        xyz_m: tuple[float, float, float],
        rgba: tuple[float, ...],
        yaw_rad: float = 0.0,
    ) -> int:
        c = self.client
        shape = pb.createCollisionShape(pb.GEOM_BOX, halfExtents=half_m, physicsClientId=c)
        visual = pb.createVisualShape(
            pb.GEOM_BOX, halfExtents=half_m, rgbaColor=rgba, physicsClientId=c
        )
        orn = pb.getQuaternionFromEuler((0.0, 0.0, yaw_rad))
        return int(pb.createMultiBody(0.0, shape, visual, xyz_m, orn, physicsClientId=c))

    def _build_field(self) -> int:
        f = self.spec.field
        c = self.client
        sx, sy = f.size_m[0] / 2.0, f.size_m[1] / 2.0
        floor = self._box((sx, sy, 0.05), (0.0, 0.0, -0.05), (1, 1, 1, 1))
        pb.changeVisualShape(
            floor, -1, textureUniqueId=self._texture(1, f.texture_px), physicsClientId=c
        )
        pb.changeDynamics(
            floor,
            -1,
            lateralFriction=f.lateral_friction,
            rollingFriction=0.0,
            spinningFriction=0.0,
            physicsClientId=c,
        )
        h = f.wall_height_m / 2.0
        walls = [
            ((0.02, sy, h), (sx + 0.02, 0.0, h)),
            ((0.02, sy, h), (-sx - 0.02, 0.0, h)),
            ((sx + 0.04, 0.02, h), (0.0, sy + 0.02, h)),
            ((sx + 0.04, 0.02, h), (0.0, -sy - 0.02, h)),
        ]
        wall_texture = self._texture(2, max(16, f.texture_px // 2))
        for half, xyz in walls:
            wall = self._box(half, xyz, (1, 1, 1, 1))
            pb.changeVisualShape(wall, -1, textureUniqueId=wall_texture, physicsClientId=c)
        return floor

    def _build_ball(self) -> int:
        b = self.spec.ball
        assert b is not None
        c = self.client
        shape = pb.createCollisionShape(pb.GEOM_SPHERE, radius=b.radius_m, physicsClientId=c)
        visual = pb.createVisualShape(
            pb.GEOM_SPHERE, radius=b.radius_m, rgbaColor=COLOURS[b.color], physicsClientId=c
        )
        ball = int(
            pb.createMultiBody(b.mass_kg, shape, visual, (*b.xy_m, b.radius_m), physicsClientId=c)
        )
        # pybullet's effective rolling coefficient is rf_ball·lf_floor + rf_floor·lf_ball (m)
        # and a solid ball decelerates at c·g / (1.4 R); the floor's rf is 0.
        coefficient = b.roll_decel_m_s2 * 1.4 * b.radius_m / GRAVITY_M_S2
        pb.changeDynamics(
            ball,
            -1,
            lateralFriction=b.lateral_friction,
            rollingFriction=coefficient / self.spec.field.lateral_friction,
            spinningFriction=0.001,
            linearDamping=0.0,
            angularDamping=0.0,
            localInertiaDiagonal=[0.4 * b.mass_kg * b.radius_m**2] * 3,
            physicsClientId=c,
        )
        return ball

    def _build_pole(self, pole: PoleSpec) -> int:
        c = self.client
        r, h = pole.width_m / 2.0, pole.height_m
        shape = pb.createCollisionShape(pb.GEOM_CYLINDER, radius=r, height=h, physicsClientId=c)
        visual = pb.createVisualShape(
            pb.GEOM_CYLINDER, radius=r, length=h, rgbaColor=COLOURS[pole.color], physicsClientId=c
        )
        return int(pb.createMultiBody(0.0, shape, visual, (*pole.xy_m, h / 2.0), physicsClientId=c))

    def _build_obstacle(self, o: ObstacleSpec) -> int:
        half = (o.size_m[0] / 2.0, o.size_m[1] / 2.0, o.size_m[2] / 2.0)
        rgba = COLOURS[o.color]
        return self._box(half, (*o.xy_m, half[2]), rgba, o.heading_rad)

    def _build_target(self, t: TargetSpec) -> int:
        c = self.client
        shape = pb.createCollisionShape(
            pb.GEOM_CYLINDER, radius=t.radius_m, height=t.height_m, physicsClientId=c
        )
        visual = pb.createVisualShape(
            pb.GEOM_CYLINDER,
            radius=t.radius_m,
            length=t.height_m,
            rgbaColor=COLOURS[t.color],
            physicsClientId=c,
        )
        return int(
            pb.createMultiBody(0.0, shape, visual, (*t.xy_m, t.height_m / 2.0), physicsClientId=c)
        )

    # --- motion and fixtures ----------------------------------------------------------
    def advance(self, dt_s: float) -> None:
        """Move the moving obstacles on by ``dt_s``."""
        for obstacle in self.obstacles.values():
            if obstacle.speed_m_s <= 0.0:
                continue
            obstacle.elapsed_s += dt_s
            x, y = obstacle.xy_at(obstacle.elapsed_s)
            half_z = obstacle.spec.size_m[2] / 2.0
            orn = pb.getQuaternionFromEuler((0.0, 0.0, obstacle.heading_rad))
            pb.resetBasePositionAndOrientation(
                obstacle.id, (x, y, half_z), orn, physicsClientId=self.client
            )

    def place_ball(self, xy_m: tuple[float, float], speed_m_s: float, heading_rad: float) -> None:
        """Put the ball at ``xy_m`` rolling (without slip) at ``speed_m_s`` along the heading."""
        if self.ball_id is None or self.spec.ball is None:
            raise ValueError("this world has no ball")
        r = self.spec.ball.radius_m
        vx, vy = speed_m_s * math.cos(heading_rad), speed_m_s * math.sin(heading_rad)
        pb.resetBasePositionAndOrientation(
            self.ball_id, (*xy_m, r), (0, 0, 0, 1), physicsClientId=self.client
        )
        # Rolling on the floor: ω = ẑ × v / R ... i.e. (−vy, vx, 0) / R.
        pb.resetBaseVelocity(
            self.ball_id, (vx, vy, 0.0), (-vy / r, vx / r, 0.0), physicsClientId=self.client
        )

    def place_obstacle(
        self, name: str, xy_m: tuple[float, float], speed_m_s: float, heading_rad: float
    ) -> None:
        """Move an obstacle; a speed makes it shuttle along the heading from there."""
        if name not in self.obstacles:
            raise ValueError(f"no obstacle {name!r} (known: {sorted(self.obstacles)})")
        obstacle = self.obstacles[name]
        obstacle.origin_xy_m = np.array(xy_m)
        obstacle.speed_m_s = speed_m_s
        obstacle.heading_rad = heading_rad
        obstacle.elapsed_s = 0.0
        half_z = obstacle.spec.size_m[2] / 2.0
        orn = pb.getQuaternionFromEuler((0.0, 0.0, heading_rad))
        pb.resetBasePositionAndOrientation(
            obstacle.id, (*xy_m, half_z), orn, physicsClientId=self.client
        )

    def inside(self, xy_m: tuple[float, float]) -> bool:
        """True when a point lies on the field."""
        sx, sy = self.spec.field.size_m
        return abs(xy_m[0]) <= sx / 2.0 and abs(xy_m[1]) <= sy / 2.0
