"""Robot specs as data: pydantic models of the TOML files in ``sim/robots/``.

A body is links (one primitive shape each, with mass and optional inertia), joints (a tree),
colours, foot force sensors, a camera and a controller name. Loading a spec gives a clear
:class:`SpecError` naming the file and the field at fault, so a new body needs no code change.
The format is documented in ``sim/robots/README.md``.
"""

from __future__ import annotations

import math
import tomllib
from pathlib import Path
from typing import Annotated, Any, Literal

from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

ROBOTS_DIR = Path(__file__).parent / "robots"

Vec3 = tuple[float, float, float]
Rgba = tuple[float, float, float, float]
Positive = Annotated[float, Field(gt=0.0)]

#: Colour names a spec may use instead of an RGBA list (vision finds objects by colour).
COLOURS: dict[str, Rgba] = {
    "yellow": (1.0, 0.85, 0.0, 1.0),
    "orange": (1.0, 0.45, 0.0, 1.0),
    "white": (0.95, 0.95, 0.95, 1.0),
    "grey": (0.55, 0.55, 0.58, 1.0),
    "dark": (0.18, 0.18, 0.2, 1.0),
    "black": (0.05, 0.05, 0.05, 1.0),
    "blue": (0.15, 0.3, 0.8, 1.0),
    "red": (0.8, 0.1, 0.1, 1.0),
    "green": (0.1, 0.7, 0.2, 1.0),
    "silver": (0.75, 0.75, 0.78, 1.0),
}


class SpecError(ValueError):
    """A robot spec that cannot be built, with the file and the field at fault."""


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)


class LinkSpec(_Strict):
    """One rigid link: a single primitive shape whose centre is also its centre of mass."""

    name: str = Field(min_length=1)
    shape: Literal["box", "sphere", "capsule", "cylinder"]
    size_m: tuple[float, ...] = Field(
        description="box: [x, y, z] edges; sphere: [radius]; capsule, cylinder: [radius, "
        "length] along the shape's z (a capsule's length excludes its end caps)."
    )
    mass_kg: Positive
    inertia_kg_m2: Vec3 | None = Field(
        default=None, description="Principal moments in the shape frame; from shape if absent."
    )
    xyz_m: Vec3 = (0.0, 0.0, 0.0)
    rpy_rad: Vec3 = (0.0, 0.0, 0.0)
    color: str | Rgba = "grey"
    lateral_friction: float = Field(default=1.0, ge=0.0)
    rolling_friction: float = Field(default=0.0, ge=0.0)
    spinning_friction: float = Field(default=0.0, ge=0.0)
    collide: bool = True

    @model_validator(mode="after")
    def _shape_size(self) -> LinkSpec:
        need = {"box": 3, "sphere": 1, "capsule": 2, "cylinder": 2}[self.shape]
        if len(self.size_m) != need:
            raise ValueError(f"a {self.shape} needs {need} sizes in size_m, got {self.size_m}")
        if any(s <= 0.0 for s in self.size_m):
            raise ValueError(f"size_m must be positive, got {self.size_m}")
        if self.inertia_kg_m2 is not None and any(i <= 0.0 for i in self.inertia_kg_m2):
            raise ValueError(f"inertia_kg_m2 must be positive, got {self.inertia_kg_m2}")
        if isinstance(self.color, str) and self.color not in COLOURS:
            raise ValueError(f"unknown colour {self.color!r}; use one of {sorted(COLOURS)}")
        return self

    @property
    def rgba(self) -> Rgba:
        """The colour as RGBA in 0..1."""
        return COLOURS[self.color] if isinstance(self.color, str) else self.color


class JointSpec(_Strict):
    """A joint from ``parent`` to ``child``; its origin is the child's frame in the parent's."""

    name: str = Field(min_length=1)
    type: Literal["revolute", "continuous", "fixed"]
    parent: str
    child: str
    xyz_m: Vec3 = (0.0, 0.0, 0.0)
    rpy_rad: Vec3 = (0.0, 0.0, 0.0)
    axis: Vec3 = (0.0, 0.0, 1.0)
    lower_rad: float | None = None
    upper_rad: float | None = None
    max_torque_n_m: float | None = Field(default=None, gt=0.0)
    max_velocity_rad_s: float | None = Field(default=None, gt=0.0)

    @model_validator(mode="after")
    def _limits(self) -> JointSpec:
        if self.type == "fixed":
            return self
        if math.hypot(*self.axis) < 1e-9:
            raise ValueError(f"axis {self.axis} has no direction")
        if self.max_torque_n_m is None or self.max_velocity_rad_s is None:
            raise ValueError("a moving joint needs max_torque_n_m and max_velocity_rad_s")
        if self.type == "revolute":
            if self.lower_rad is None or self.upper_rad is None:
                raise ValueError("a revolute joint needs lower_rad and upper_rad")
            if not self.lower_rad < self.upper_rad:
                raise ValueError(f"lower_rad {self.lower_rad} >= upper_rad {self.upper_rad}")
        return self

    @property
    def actuated(self) -> bool:
        """True for joints the firmware drives (every joint that is not fixed)."""
        return self.type != "fixed"


class FootSpec(_Strict):
    """Four force-sensing points on a foot's sole (the paper's FSRs), in the foot link's frame."""

    name: str = Field(min_length=1, description="left or right (left first in messages).")
    link: str
    sensors_xy_m: tuple[tuple[float, float], ...] = Field(
        description="Four points, the corners of an axis-aligned rectangle (x forward, y left)."
    )
    sole_z_m: float = Field(description="Height of the sole plane in the foot link's frame.")

    @model_validator(mode="after")
    def _rectangle(self) -> FootSpec:
        xs = {p[0] for p in self.sensors_xy_m}
        ys = {p[1] for p in self.sensors_xy_m}
        if len(self.sensors_xy_m) != 4 or len(xs) != 2 or len(ys) != 2:
            raise ValueError("sensors_xy_m must be the 4 corners of an axis-aligned rectangle")
        return self


class CameraSpec(_Strict):
    """The camera: where it is mounted, its lens and its resolution.

    With ``rpy_rad`` zero the camera looks along the link's +x with image-up along +z; a
    positive pitch tilts it down.
    """

    link: str
    xyz_m: Vec3 = (0.0, 0.0, 0.0)
    rpy_rad: Vec3 = (0.0, 0.0, 0.0)
    lens: Literal["pinhole", "equidistant", "stereographic"] = Field(
        description="pinhole r = f·tan θ; equidistant fish-eye r = f·θ; stereographic "
        "semi-fish-eye r = 2f·tan(θ/2) (milder)."
    )
    fov_deg: float = Field(gt=0.0, lt=360.0, description="Full horizontal field of view.")
    width_px: int = Field(default=160, ge=8, le=2048)
    height_px: int = Field(default=120, ge=8, le=2048)
    period_s: Positive = 0.1
    near_m: Positive = 0.01
    far_m: Positive = 20.0
    render_scale: float = Field(
        default=0.75,
        gt=0.0,
        le=4.0,
        description="Focal length of the intermediate pinhole render relative to the lens's "
        "centre focal length (fish-eye lenses only; lower is faster and blurrier).",
    )
    render_views: int = Field(
        default=1,
        ge=1,
        le=5,
        description="Pinhole renders turned side by side across the horizontal field "
        "(fish-eye lenses only): a wide field needs fewer pixels in several narrower renders.",
    )

    @model_validator(mode="after")
    def _lens_field(self) -> CameraSpec:
        if self.lens == "pinhole" and self.fov_deg >= 170.0:
            raise ValueError(f"a pinhole lens cannot see {self.fov_deg}° (use a fish-eye)")
        if self.far_m <= self.near_m:
            raise ValueError(f"far_m {self.far_m} must exceed near_m {self.near_m}")
        return self

    @property
    def lens_id(self) -> str:
        """Lens model and field, as the robot description names it."""
        return f"{self.lens}-{self.fov_deg:g}"


class ControllerSpec(BaseModel):
    """The firmware by registry name, plus its own parameters (checked by the firmware)."""

    model_config = ConfigDict(extra="allow", frozen=True)

    name: str = Field(min_length=1)

    @property
    def params(self) -> dict[str, Any]:
        """Every key of the table except ``name``."""
        return dict(self.model_extra or {})


class RobotSpec(_Strict):
    """A whole body."""

    name: str = Field(min_length=1, pattern=r"^[A-Za-z0-9_\-.]+$")
    kind: Literal["humanoid", "mobile"]
    description: str = ""
    fall_tilt_rad: Positive = Field(default=0.8, description="Torso tilt that counts as a fall.")
    proprio_period_s: Positive = Field(default=0.05, description="Proprioception period.")
    links: tuple[LinkSpec, ...] = Field(min_length=1)
    joints: tuple[JointSpec, ...] = ()
    feet: tuple[FootSpec, ...] = ()
    camera: CameraSpec
    controller: ControllerSpec

    @model_validator(mode="after")
    def _tree(self) -> RobotSpec:
        links = [link.name for link in self.links]
        _unique("link", links)
        _unique("joint", [j.name for j in self.joints])
        children: set[str] = set()
        for joint in self.joints:
            for end in (joint.parent, joint.child):
                if end not in links:
                    raise ValueError(f"joint {joint.name!r} names unknown link {end!r}")
            if joint.child in children:
                raise ValueError(f"link {joint.child!r} is the child of two joints")
            children.add(joint.child)
        roots = [name for name in links if name not in children]
        if len(roots) != 1:
            raise ValueError(f"the links must form one tree with one root, roots are {roots}")
        reached = {roots[0]}
        frontier = [roots[0]]
        while frontier:
            parent = frontier.pop()
            for joint in self.joints:
                if joint.parent == parent and joint.child not in reached:
                    reached.add(joint.child)
                    frontier.append(joint.child)
        if reached != set(links):
            raise ValueError(f"links {sorted(set(links) - reached)} are not reached from root")
        for where, link in [("camera", self.camera.link)] + [
            (f"foot {f.name!r}", f.link) for f in self.feet
        ]:
            if link not in links:
                raise ValueError(f"{where} is mounted on unknown link {link!r}")
        return self

    @property
    def root(self) -> LinkSpec:
        """The link no joint has as child (the base)."""
        children = {j.child for j in self.joints}
        return next(link for link in self.links if link.name not in children)

    @property
    def actuated_joints(self) -> list[JointSpec]:
        """Joints the firmware drives, in spec order (the order of proprioception vectors)."""
        return [j for j in self.joints if j.actuated]

    def link(self, name: str) -> LinkSpec:
        """The link called ``name``."""
        return next(link for link in self.links if link.name == name)


def _unique(what: str, names: list[str]) -> None:
    dupes = sorted({n for n in names if names.count(n) > 1})
    if dupes:
        raise ValueError(f"{what} names must be unique, repeated: {dupes}")


def resolve(name_or_path: str | Path) -> Path:
    """A spec file from a path, or a name of a file in ``sim/robots/`` (``mobile``)."""
    path = Path(name_or_path)
    if path.suffix == ".toml" or path.exists():
        return path
    return ROBOTS_DIR / f"{name_or_path}.toml"


def parse(data: dict[str, Any], source: str = "<spec>") -> RobotSpec:
    """Validate a parsed TOML table; raise SpecError naming the field at fault."""
    try:
        return RobotSpec.model_validate(data)
    except ValidationError as exc:
        problems = []
        for error in exc.errors():
            problems.append(f"{_where(data, error['loc'])}: {error['msg']}")
        raise SpecError(f"{source}: " + "; ".join(problems)) from None


def _where(data: dict[str, Any], loc: tuple[int | str, ...]) -> str:
    """A field path like ``joints[3] ('l_knee').type``, naming list items by their name."""
    parts: list[str] = []
    node: Any = data
    for step in loc:
        if isinstance(step, int):
            label = f"[{step}]"
            if isinstance(node, list) and step < len(node) and isinstance(node[step], dict):
                named = node[step].get("name")
                if named:
                    label += f" ({named!r})"
            parts.append(label)
        else:
            parts.append(("." if parts else "") + str(step))
        node = node[step] if _indexable(node, step) else None
    return "".join(parts) or "spec"


def _indexable(node: Any, step: int | str) -> bool:
    if isinstance(node, list) and isinstance(step, int):
        return step < len(node)
    return isinstance(node, dict) and step in node


def load(name_or_path: str | Path) -> RobotSpec:
    """Load a spec by name (``sim/robots/<name>.toml``) or by path."""
    path = resolve(name_or_path)
    try:
        data = tomllib.loads(path.read_text())
    except FileNotFoundError:
        known = sorted(p.stem for p in ROBOTS_DIR.glob("*.toml"))
        raise SpecError(f"no robot spec {str(name_or_path)!r} (known: {known})") from None
    except tomllib.TOMLDecodeError as exc:
        raise SpecError(f"{path}: not valid TOML: {exc}") from None
    return parse(data, str(path))
