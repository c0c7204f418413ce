"""The report: goals against the five-seed benchmark, captioned figures with units, one panel
per coordination episode; and the console lines that lead a user to it."""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import matplotlib.pyplot as plt
import numpy as np
import pytest
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.patches import Circle, Rectangle
from rich.console import Console

from orchestrator.goals import FIVE_SEEDS_COMMAND, SKETCH_GOALS
from orchestrator.paths import DEFAULT_COMPOSE
from orchestrator.sketch import report, run
from orchestrator.sketch.experiment import Episode
from orchestrator.sketch.layout import TARGET_XY_M
from orchestrator.sketch.phases import EVALUATIONS, Budget, SketchResults, check_basis
from orchestrator.sketch.report import FIGURES, goal_rows
from services.models.motion_basis import fit_basis
from sim.firmware.wheels import LEVELS, action_names


def _summary(**coordination: Any) -> dict[str, Any]:
    return {
        "svd": {"K": 2, "corr_rotation": 0.995, "corr_translation": 0.975},
        "pursuit": {"success_rate": 1.0, "episodes": 20},
        "coordination": {
            "success_rate": 0.55,
            "collision_rate": 0.4,
            "episodes": 20,
            "collisions_unseen": 0.15,
            **coordination,
        },
        "shuttle_m_s": 0.15,
        "learn_wall_s": 201.2,
    }


def test_each_goal_is_judged_by_its_threshold() -> None:
    rows = goal_rows(_summary())
    assert [row.met for row in rows] == ["yes", "yes", "yes", "**no**", "**no**", "yes"]
    assert rows[0].measured == "K = 2"
    assert rows[1].measured.startswith("0.995 / 0.975")
    assert "shuttle at 0.15 m/s" in rows[3].goal
    assert rows[3].measured == "0.55 of 20"
    assert rows[4].measured == "0.40 of 20 (with under 0.6 s in view: 0.15)"


def test_a_part_left_out_is_not_run_and_a_met_goal_is_met() -> None:
    met = goal_rows(_summary(success_rate=0.95, collision_rate=0.05))
    assert [row.met for row in met[3:5]] == ["yes", "yes"]
    left_out = goal_rows(_summary(episodes=0))
    assert [row.met for row in left_out[3:5]] == ["not run", "not run"]
    assert left_out[3].reading == "not run in this run"
    summary = _summary()
    summary["svd"]["K"] = 3
    assert goal_rows(summary)[0].met == "**no**"


def test_goals_carry_the_documented_five_seed_figures() -> None:
    """The README's per-seed table (sketch_seeds.py): the reference a run is read against."""
    rows = {name: row for name, row in zip(SKETCH_GOALS, goal_rows(_summary()), strict=True)}
    assert rows["pursuit_success"].five_seeds == "mean 0.98 (range 0.95–1.00)"
    assert rows["coordination_success"].five_seeds == "mean 0.59 (range 0.10–0.80)"
    assert rows["coordination_collisions"].five_seeds == "mean 0.20 (range 0.10–0.30)"
    assert rows["basis_k"].five_seeds == "2 on every seed"
    assert rows["basis_corr"].five_seeds.startswith("range 0.956–0.984")
    # Stages 1–3 were not timed over five seeds: said so, no figure made up.
    assert rows["learn_wall_s"].five_seeds == "not measured"
    assert rows["learn_wall_s"].reading.startswith("not measured over five seeds")
    assert "sketch_seeds.py --seeds 0,1,2,3,4" in FIVE_SEEDS_COMMAND
    assert FIVE_SEEDS_COMMAND in "\n".join(report.goals_table(_summary()))


def test_the_reading_tells_a_typical_miss_from_an_unlucky_one() -> None:
    rows = goal_rows(_summary(success_rate=0.5, collision_rate=0.3))
    assert rows[3].reading.startswith("this run is typical of the five seeds")
    assert "not met by the design (docs/motion-sketch.md)" in rows[3].reading
    unlucky = _summary()
    unlucky["pursuit"]["success_rate"] = 0.9
    pursuit = goal_rows(unlucky)[2]
    assert pursuit.met == "**no**"
    assert pursuit.reading.startswith("this run is worse than all five seeds")
    assert "meets the goal on average" in pursuit.reading and "unlucky" in pursuit.reading
    assert pursuit.reading.endswith("one episode is 0.05 of 20")


def test_at_another_shuttle_speed_the_reference_is_not_claimed() -> None:
    summary = _summary()
    summary["shuttle_m_s"] = 0.05
    row = goal_rows(summary)[3]
    assert row.five_seeds == "measured at 0.15 m/s only"
    assert "no five-seed figure" in row.reading


def _flows() -> tuple[np.ndarray, np.ndarray]:
    """Window centres on the 160×120 image and each action's flow: a turn sweeps the floor
    sideways, a drive moves it down the image and fans it out."""
    xs, ys = np.meshgrid(np.linspace(28, 132, 7), np.linspace(28, 92, 7))
    centers = np.stack([xs.ravel(), ys.ravel()], axis=1)
    unit = (centers - [80.0, 20.0]) / 60.0
    speed = dict(zip(LEVELS, (-2.0, -1.0, 0.0, 1.0, 2.0), strict=True))
    flows = []
    for name in action_names():
        left, right = (speed[w] for w in name.split("_"))
        turn, drive = (right - left) * 3.0, (left + right) * 2.0
        flows.append(np.stack([-turn + drive * unit[:, 0], drive * unit[:, 1]], axis=1))
    return centers, np.array(flows)


def _episode(n: int, touched: bool, collided: bool) -> Episode:
    start = (-1.0 + 0.1 * n, -1.0)
    path = [start, ((start[0] + TARGET_XY_M[0]) / 2, 0.0), TARGET_XY_M]
    return Episode(
        task="coordinate",
        outcome="touch" if touched else "timeout",
        sim_s=20.0 + n,
        actions=60,
        collided=collided,
        touched=touched,
        trajectory_xy_m=path,
        obstacles={"box": (0.3, -0.4, 0.0, 0.0), "shuttle": (0.9, -0.6, 0.15, math.pi / 2)},
        collided_with=["shuttle"] if collided else [],
        collision_warning_s=0.3 if collided else None,
    )


@pytest.fixture(scope="module")
def results() -> SketchResults:
    centers, flows = _flows()
    basis = fit_basis(action_names(), flows, centers)
    truth = {a: (f[0, 0], f[:, 1].mean()) for a, f in zip(basis.actions, flows, strict=True)}
    learning = [
        Episode("pursue", "touch" if i % 3 else "timeout", 5.0, 5 + i, False, i % 3 > 0, [])
        for i in range(30)
    ]
    coordination = [_episode(n, n % 3 != 1, n % 3 == 2) for n in range(7)]
    return SketchResults(
        check_basis(basis, truth),
        pursuit_learning=learning,
        evaluation={"pursuit": learning[:5], "coordination": coordination},
        learn_wall_s=300.0,
    )


@pytest.fixture(scope="module")
def drawn(results: SketchResults) -> Iterator[dict[str, Figure]]:
    figures = report.draw(results)
    yield figures
    for fig in figures.values():
        plt.close(fig)


def test_every_figure_has_a_caption_saying_what_to_look_for(results: SketchResults) -> None:
    captions = report.captions(results)
    assert set(captions) == set(FIGURES)
    for title, caption in captions.values():
        assert title and "Look for:" in caption
    for name, figure in [("flows", "Fig. 2"), ("delta_error", "Fig. 3"), ("components", "Fig. 4")]:
        assert figure in captions[name][0]
    assert "Fig. 5" in captions["actions"][0] and "Fig. 7b" in captions["actions"][0]
    assert "no paper figure" in captions["trajectories"][0]


def _visible(fig: Figure) -> list[Axes]:
    return [ax for ax in fig.axes if ax.axison]


def _label(ax: Axes, fig: Figure, which: str) -> str:
    """The axis's label, or a shared or twin sibling's, or the figure's common label."""
    shared = ax.get_shared_x_axes() if which == "x" else ax.get_shared_y_axes()
    for other in shared.get_siblings(ax):
        label = other.get_xlabel() if which == "x" else other.get_ylabel()
        if label:
            return label
    return fig.get_supxlabel() if which == "x" else fig.get_supylabel()


def test_every_axis_is_labelled_and_quantities_have_units(drawn: dict[str, Figure]) -> None:
    assert set(drawn) == set(FIGURES)
    for name, fig in drawn.items():
        for ax in _visible(fig):
            assert _label(ax, fig, "x"), f"{name}: an axis without an x label"
            assert _label(ax, fig, "y"), f"{name}: an axis without a y label"
    for name in ("flows", "components"):
        for ax in _visible(drawn[name]):
            assert "[px]" in ax.get_xlabel() and "[px]" in ax.get_ylabel()
    actions = _visible(drawn["actions"])[0]
    assert "[px per frame]" in actions.get_xlabel() and "[px per frame]" in actions.get_ylabel()
    assert "[px per window per frame]" in _visible(drawn["delta_error"])[0].get_ylabel()
    assert "s each" in _visible(drawn["learning"])[0].get_ylabel()
    assert "[m]" in drawn["trajectories"].get_supxlabel()
    assert "[m]" in drawn["trajectories"].get_supylabel()


def test_trajectories_are_one_panel_per_episode_on_one_scale(
    drawn: dict[str, Figure], results: SketchResults
) -> None:
    panels = _visible(drawn["trajectories"])
    assert len(panels) == len(results.evaluation["coordination"])
    assert len({(ax.get_xlim(), ax.get_ylim()) for ax in panels}) == 1
    for ax, episode in zip(panels, results.evaluation["coordination"], strict=True):
        assert any(isinstance(p, Circle) for p in ax.patches)  # the target
        assert sum(isinstance(p, Rectangle) for p in ax.patches) == 2  # box and shuttle
        assert len(ax.lines) >= 3  # the shuttle's beat, the path and its start
        assert f"({episode.sim_s:.0f} s)" in ax.get_title()
    assert "hit shuttle" in panels[2].get_title() and "out of time" in panels[1].get_title()


def test_the_running_mean_does_not_fall_at_the_ends() -> None:
    assert np.allclose(report._running(np.ones(30), 5), 1.0)


def test_the_actions_are_spelled_out_in_the_papers_order() -> None:
    assert tuple(report.WHEEL_LEVELS) == LEVELS
    assert report.action_meaning("qb_qb") == "both wheels quick back"
    assert report.action_meaning("qf_sf") == "left quick forward, right slow forward"
    table = "\n".join(report.actions_table())
    for i, name in enumerate(action_names()):
        assert f"{i + 1}: `{name}`" in table


def test_write_puts_each_figure_with_its_caption(results: SketchResults, tmp_path: Path) -> None:
    report.write(results, tmp_path, 7, "visuomotor run sketch --seed 7")
    text = (tmp_path / "report.md").read_text()
    captions = report.captions(results)
    for name, file in FIGURES.items():
        assert (tmp_path / file).stat().st_size > 0
        title, caption = captions[name]
        assert f"### {title}\n\n![{title}]({file})\n\n{caption}\n" in text
    assert "| goal | this run | five seeds | met | what to expect |" in text
    assert "mean 0.59 (range 0.10–0.80)" in text
    assert "## Actions" in text and "`qb_qb` drives both wheels quick back" in text
    assert "services.log" not in text  # none in this folder: not claimed


def test_every_phase_the_run_starts_has_its_line() -> None:
    names = ["stage 1: wander", "stage 2: learn pursuit", "stage 3: learn obstacle tracking"]
    names += [f"eval: {part}" for part in EVALUATIONS]
    assert set(run.PHASE_LINES) == set(names)
    assert run.phase_line("stage 1: wander", 400).startswith("stage 1: wandering 400 ")
    assert run.phase_line("eval: coordination", 10).startswith("evaluation 3 of 6: coordination")
    assert run.launched(DEFAULT_COMPOSE) == ["router", "sim", "vision", "learner", "qlearner"]


def test_the_console_says_where_the_log_is_and_what_each_phase_does(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    @contextmanager
    def starting(compose_file: Path, run_dir: Path, *_: object) -> Iterator[object]:
        log = run_dir / "services.log"
        for name in ("router", "sim-sketch", "vision-mobile", "learner-mobile", "qlearner-mobile"):
            with log.open("a") as out:
                out.write(f"[launcher] started {name} (pid 1)\n[launcher] {name} is ready\n")
            time.sleep(0.1)
        time.sleep(0.4)
        yield object()

    def phases(ex: object, store: object, seed: int, budget: Budget, progress: Any) -> Any:
        for name, total in [("stage 1: wander", 400), ("eval: pursuit", 10)]:
            advance: Callable[[int], None] = progress(name, total)
            advance(total)
        return "results"

    monkeypatch.setattr(run, "experimenter", starting)
    monkeypatch.setattr(run, "run_sketch", phases)
    console = Console(record=True, width=200)
    assert run.execute(DEFAULT_COMPOSE, tmp_path, 0, Budget(), console) == "results"
    out = console.export_text()
    assert "starting 5 services (router, sim, vision, learner, qlearner); their log: " in out
    assert str(tmp_path / "services.log") in out
    assert "services up" in out and "stage 1: wandering 400 random actions" in out
    assert "learned stages 1–3 in" in out and "evaluation 1 of 6: pursuit, 10 episodes" in out
