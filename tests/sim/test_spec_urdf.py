"""Spec → URDF: inertia on every link, limits survive the round trip, bad specs say why."""

from __future__ import annotations

import copy
import tomllib
import xml.etree.ElementTree as ET
from pathlib import Path

import pybullet as pb
import pytest

from sim import spec as spec_mod
from sim.spec import SpecError
from sim.urdf import inertia_kg_m2, to_urdf

SPEC_FILES = sorted(spec_mod.ROBOTS_DIR.glob("*.toml"))


def _raw(name: str = "mobile") -> dict:
    return tomllib.loads(spec_mod.resolve(name).read_text())


@pytest.mark.parametrize("path", SPEC_FILES, ids=lambda p: p.stem)
def test_every_generated_link_has_mass_and_inertia(path: Path) -> None:
    spec = spec_mod.load(path)
    root = ET.fromstring(to_urdf(spec))
    links = root.findall("link")
    assert {link.get("name") for link in links} == {link.name for link in spec.links}
    for link in links:
        inertial = link.find("inertial")
        assert inertial is not None, link.get("name")
        mass, inertia = inertial.find("mass"), inertial.find("inertia")
        assert mass is not None and inertia is not None, link.get("name")
        assert float(mass.attrib["value"]) > 0
        moments = [float(inertia.attrib[k]) for k in ("ixx", "iyy", "izz")]
        assert all(m > 0 for m in moments), (link.get("name"), moments)
        a, b, c = sorted(moments)
        assert a + b >= c * (1 - 1e-9), "moments violate the triangle inequality"


@pytest.mark.parametrize("path", SPEC_FILES, ids=lambda p: p.stem)
def test_pybullet_keeps_masses_inertia_and_joint_limits(path: Path, tmp_path: Path) -> None:
    spec = spec_mod.load(path)
    urdf_path = tmp_path / "robot.urdf"
    urdf_path.write_text(to_urdf(spec))
    client = pb.connect(pb.DIRECT)
    try:
        body = pb.loadURDF(
            str(urdf_path), flags=pb.URDF_USE_INERTIA_FROM_FILE, physicsClientId=client
        )
        by_name = {spec.root.name: -1}
        for j in range(pb.getNumJoints(body, physicsClientId=client)):
            info = pb.getJointInfo(body, j, physicsClientId=client)
            by_name[info[12].decode()] = j
            joint = next(s for s in spec.joints if s.name == info[1].decode())
            if joint.type == "revolute":
                assert info[8] == pytest.approx(joint.lower_rad)
                assert info[9] == pytest.approx(joint.upper_rad)
            if joint.actuated:
                assert info[10] == pytest.approx(joint.max_torque_n_m)
                assert info[11] == pytest.approx(joint.max_velocity_rad_s)
        for link in spec.links:
            mass, _, inertia = pb.getDynamicsInfo(body, by_name[link.name], physicsClientId=client)[
                :3
            ]
            assert mass == pytest.approx(link.mass_kg)
            assert sorted(inertia) == pytest.approx(sorted(inertia_kg_m2(link)), rel=1e-6)
    finally:
        pb.disconnect(client)


def test_capsule_inertia_lies_between_its_cylinder_and_its_bounding_cylinder() -> None:
    capsule = spec_mod.LinkSpec(name="c", shape="capsule", size_m=(0.02, 0.1), mass_kg=1.0)
    inner = spec_mod.LinkSpec(name="i", shape="cylinder", size_m=(0.02, 0.1), mass_kg=1.0)
    outer = spec_mod.LinkSpec(name="o", shape="cylinder", size_m=(0.02, 0.14), mass_kg=1.0)
    assert inertia_kg_m2(inner)[0] < inertia_kg_m2(capsule)[0] < inertia_kg_m2(outer)[0]


def test_unknown_joint_type_names_the_joint_and_field() -> None:
    data = _raw()
    data["joints"][1]["type"] = "ball"
    with pytest.raises(SpecError, match=r"joints\[1\] \('right_wheel_joint'\)\.type"):
        spec_mod.parse(data, "bad.toml")


def test_negative_mass_names_the_link() -> None:
    data = _raw()
    data["links"][2]["mass_kg"] = -0.2
    with pytest.raises(SpecError, match=r"bad\.toml: links\[2\] \('right_wheel'\)\.mass_kg"):
        spec_mod.parse(data, "bad.toml")


def test_missing_camera_is_reported() -> None:
    data = _raw()
    del data["camera"]
    with pytest.raises(SpecError, match=r"camera: Field required"):
        spec_mod.parse(data, "bad.toml")


@pytest.mark.parametrize(
    ("edit", "message"),
    [
        (lambda d: d["joints"][0].update(child="nowhere"), "unknown link 'nowhere'"),
        (lambda d: d["joints"][0].update(child="chassis"), "not reached from root"),
        (lambda d: d["joints"][0].update(type="revolute"), "needs lower_rad"),
        (lambda d: d["links"][0].update(size_m=[0.1, 0.2]), "needs 3 sizes"),
        (lambda d: d["links"][0].update(color="mauve"), "unknown colour"),
        (lambda d: d["camera"].update(link="head"), "unknown link 'head'"),
        (lambda d: d.update(wheelbase=3), "wheelbase: Extra inputs"),
    ],
)
def test_other_errors_say_what_is_wrong(edit, message: str) -> None:  # type: ignore[no-untyped-def]
    data = copy.deepcopy(_raw())
    edit(data)
    with pytest.raises(SpecError, match=message):
        spec_mod.parse(data, "bad.toml")


def test_a_spec_loads_from_any_path(tmp_path: Path) -> None:
    path = tmp_path / "other.toml"
    path.write_text(spec_mod.resolve("mobile").read_text().replace('"mobile"', '"other"', 1))
    assert spec_mod.load(str(path)).name == "other"
    with pytest.raises(SpecError, match="no robot spec"):
        spec_mod.load("no_such_robot")
