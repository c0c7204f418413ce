"""Where the sim puts the robots it is given: a robot the layout names keeps its placement, the
others take the layout's unclaimed placements in order, then line up; in order, every robot
takes the next placement whatever its name."""

from __future__ import annotations

from sim.core import robot_placements
from sim.service import SimSettings, build_core
from sim.world import WorldSpec, load_world


def _poses(world: WorldSpec) -> dict[str, tuple[str, tuple[float, float], float]]:
    return {p.name: (p.spec, p.xy_m, p.yaw_rad) for p in world.robots}


PASS = load_world("pass")
FIRST, SECOND = ((p.xy_m, p.yaw_rad) for p in PASS.robots)


def test_names_the_layout_has_keep_their_placements_in_any_order() -> None:
    placed = _poses(robot_placements(PASS, ["hoap2", "hoap1"]))
    assert placed == {"hoap2": ("hoap2", *SECOND), "hoap1": ("hoap1", *FIRST)}


def test_a_new_name_takes_the_placement_no_robot_has_claimed() -> None:
    assert _poses(robot_placements(PASS, ["hoap3=hoap1", "hoap1"])) == {
        "hoap3": ("hoap1", *SECOND),
        "hoap1": ("hoap1", *FIRST),
    }
    approach = load_world("approach")  # its placement is named "robot"
    assert _poses(robot_placements(approach, ["hoap2="])) == {"hoap2": ("hoap2", (-2.5, 0.0), 0.0)}


def test_robots_past_the_layouts_placements_line_up_along_y() -> None:
    placed = _poses(robot_placements(PASS, ["a=hoap1", "b=hoap2", "c=hoap1"]))
    assert placed["a"][1:] == FIRST and placed["b"][1:] == SECOND
    assert placed["c"] == ("hoap1", (0.0, 1.2), 0.0)


def test_in_order_the_first_robot_takes_the_first_placement_whatever_its_name() -> None:
    placed = _poses(robot_placements(PASS, ["hoap2=hoap2", "hoap1=hoap1"], in_order=True))
    assert placed == {"hoap2": ("hoap2", *FIRST), "hoap1": ("hoap1", *SECOND)}


def test_a_spec_path_is_named_as_its_file() -> None:
    assert _poses(robot_placements(PASS, ["sim/robots/hoap2.toml"]))["hoap2"][0] == (
        "sim/robots/hoap2.toml"
    )


def test_the_sim_places_the_robots_its_options_give_in_order() -> None:
    settings = SimSettings(layout="pass", robots=["hoap2=hoap2", "hoap1=hoap1"], in_order=True)
    core = build_core(settings)
    try:
        assert core.world_spec.robots[0].name == "hoap2"
        assert core.robots["hoap2"].placement.xy_m == FIRST[0]
    finally:
        core.close()
