"""Spec → URDF text, with explicit inertia on every link.

pybullet gives 1 kg and a guessed inertia to a link without an ``<inertial>``, and recomputes
inertia from collision shapes unless the file is loaded with ``URDF_USE_INERTIA_FROM_FILE``;
both break a small biped, so every link here carries the inertia of its own shape and mass.
"""

from __future__ import annotations

import math
from xml.sax.saxutils import quoteattr

from sim.spec import JointSpec, LinkSpec, RobotSpec


def inertia_kg_m2(link: LinkSpec) -> tuple[float, float, float]:
    """Principal moments (ixx, iyy, izz) of the link's shape about its centre, shape frame."""
    if link.inertia_kg_m2 is not None:
        return link.inertia_kg_m2
    m = link.mass_kg
    if link.shape == "box":
        x, y, z = link.size_m
        return (m * (y * y + z * z) / 12, m * (x * x + z * z) / 12, m * (x * x + y * y) / 12)
    if link.shape == "sphere":
        (r,) = link.size_m
        i = 0.4 * m * r * r
        return (i, i, i)
    r, h = link.size_m
    if link.shape == "cylinder":
        side = m * (3 * r * r + h * h) / 12
        return (side, side, m * r * r / 2)
    # Capsule: a cylinder plus two hemispheres, mass shared by volume.
    v_cyl = math.pi * r * r * h
    v_caps = 4.0 / 3.0 * math.pi * r**3
    m_cyl = m * v_cyl / (v_cyl + v_caps)
    m_caps = m - m_cyl
    axial = m_cyl * r * r / 2 + m_caps * 0.4 * r * r
    side = m_cyl * (h * h / 12 + r * r / 4) + m_caps * (0.4 * r * r + h * h / 4 + 3 * h * r / 8)
    return (side, side, axial)


def _f(x: float) -> str:
    return f"{x:.9g}"


def _v(values: tuple[float, ...]) -> str:
    return " ".join(_f(v) for v in values)


def _geometry(link: LinkSpec) -> str:
    if link.shape == "box":
        return f'<box size="{_v(link.size_m)}"/>'
    if link.shape == "sphere":
        return f'<sphere radius="{_f(link.size_m[0])}"/>'
    r, h = link.size_m
    return f'<{link.shape} radius="{_f(r)}" length="{_f(h)}"/>'


def _link(link: LinkSpec) -> str:
    ixx, iyy, izz = inertia_kg_m2(link)
    origin = f'<origin xyz="{_v(link.xyz_m)}" rpy="{_v(link.rpy_rad)}"/>'
    geometry = _geometry(link)
    collision = (
        f"    <collision>{origin}<geometry>{geometry}</geometry></collision>\n"
        if link.collide
        else ""
    )
    return (
        f"  <link name={quoteattr(link.name)}>\n"
        f'    <inertial>{origin}<mass value="{_f(link.mass_kg)}"/>'
        f'<inertia ixx="{_f(ixx)}" ixy="0" ixz="0" iyy="{_f(iyy)}" iyz="0" izz="{_f(izz)}"/>'
        "</inertial>\n"
        f"    <visual>{origin}<geometry>{geometry}</geometry>"
        f"<material name={quoteattr(link.name + '_colour')}>"
        f'<color rgba="{_v(link.rgba)}"/></material></visual>\n'
        f"{collision}"
        f'    <contact><lateral_friction value="{_f(link.lateral_friction)}"/>'
        f'<rolling_friction value="{_f(link.rolling_friction)}"/>'
        f'<spinning_friction value="{_f(link.spinning_friction)}"/></contact>\n'
        "  </link>\n"
    )


def _joint(joint: JointSpec) -> str:
    body = (
        f"    <parent link={quoteattr(joint.parent)}/><child link={quoteattr(joint.child)}/>\n"
        f'    <origin xyz="{_v(joint.xyz_m)}" rpy="{_v(joint.rpy_rad)}"/>\n'
    )
    if joint.actuated:
        norm = math.hypot(*joint.axis)
        axis = tuple(a / norm for a in joint.axis)
        lower = joint.lower_rad if joint.lower_rad is not None else 0.0
        upper = joint.upper_rad if joint.upper_rad is not None else 0.0
        body += (
            f'    <axis xyz="{_v(axis)}"/>\n'
            f'    <limit lower="{_f(lower)}" upper="{_f(upper)}" '
            f'effort="{_f(joint.max_torque_n_m or 0.0)}" '
            f'velocity="{_f(joint.max_velocity_rad_s or 0.0)}"/>\n'
        )
    return f'  <joint name={quoteattr(joint.name)} type="{joint.type}">\n{body}  </joint>\n'


def to_urdf(spec: RobotSpec) -> str:
    """The URDF of a spec; the root link comes first, as pybullet's base."""
    root = spec.root
    links = [root, *(link for link in spec.links if link is not root)]
    return (
        '<?xml version="1.0"?>\n'
        f"<robot name={quoteattr(spec.name)}>\n"
        + "".join(_link(link) for link in links)
        + "".join(_joint(joint) for joint in spec.joints)
        + "</robot>\n"
    )
