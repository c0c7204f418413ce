"""report.md, report.json and the figures of a sketch run, like the paper's Figs. 2–5 and 7b.

Every figure gets a caption (what it shows, what to look for, which paper figure it
reproduces) and every goal a five-seed reference, so one run's figures read on their own.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any, NamedTuple

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.figure import Figure
from matplotlib.quiver import Quiver

from orchestrator.goals import (
    FIVE_SEEDS_COMMAND,
    FIVE_SEEDS_EPISODES,
    RESULTS_DOC,
    RESULTS_SECTION,
    SKETCH_GOALS,
    Goal,
)
from orchestrator.sketch.experiment import Episode
from orchestrator.sketch.layout import BOX, FIELD_HALF_M, SHUTTLE, TARGET
from orchestrator.sketch.phases import (
    SHUTTLE_M_S,
    SHUTTLE_TRAVEL_M,
    Budget,
    SketchResults,
    StageOne,
    save_json,
)
from orchestrator.sketch.processes import ROBOT
from orchestrator.sketch.sight import REACT_S
from services.models.motion_basis import MotionBasis
from services.models.names import BASIS_MODEL
from services.qlearner.actions import action_categories
from services.runtime.model_store import ModelStore
from sim import spec

FIGURES = {
    "flows": "fig2_averaged_flows.png",
    "delta_error": "fig3_delta_error.png",
    "components": "fig4_principal_components.png",
    "actions": "fig5_action_space.png",
    "learning": "pursuit_learning_curve.png",
    "trajectories": "trajectories.png",
}
#: The wheel speed levels of the 25 actions, slowest-backward first (sim/firmware/wheels.py).
WHEEL_LEVELS = {
    "qb": "quick back",
    "sb": "slow back",
    "st": "stop",
    "sf": "slow forward",
    "qf": "quick forward",
}
_BODY = spec.load(ROBOT)
#: The camera's frame period: flows are pixels per frame.
FRAME_S = _BODY.camera.period_s
#: How long each action lasts.
ACTION_S = float(_BODY.controller.params["action_s"])
#: The camera image's size in pixels.
IMAGE_PX = (_BODY.camera.width_px, _BODY.camera.height_px)
FLOW_UNIT = "px per frame"
#: The actions Fig. 2 shows, as the paper does: action 1 and action 24.
FLOW_ACTIONS = ("qb_qb", "qf_sf")


def action_meaning(name: str) -> str:
    """``qf_sb`` → "left quick forward, right slow back"; both wheels alike said once."""
    left, right = (WHEEL_LEVELS[level] for level in name.split("_"))
    return f"both wheels {left}" if left == right else f"left {left}, right {right}"


def _longest(*flows: np.ndarray) -> float:
    """The longest arrow of all ``flows`` (N×2 each), 1 px at least."""
    return max(1.0, *(float(np.nanmax(np.linalg.norm(f, axis=1), initial=0.0)) for f in flows))


def _key_length(longest: float) -> float:
    """A round arrow length for a quiver key near half the longest arrow."""
    for length in (1.0, 2.0, 5.0, 10.0, 20.0, 50.0):
        if length >= longest / 2:
            return length
    return 100.0


#: How long the longest arrow of a figure is drawn, in image pixels (windows are ~17 px apart).
ARROW_PX = 24.0


def _quiver(
    ax: plt.Axes, centers: np.ndarray, flow: np.ndarray, title: str, longest: float
) -> Quiver:
    """A flow field on the image; ``longest`` (the figure's longest arrow) sets one scale for
    every panel of a figure, so their arrows compare."""
    q = ax.quiver(
        centers[:, 0],
        centers[:, 1],
        flow[:, 0],
        flow[:, 1],
        angles="xy",
        scale_units="xy",
        scale=longest / ARROW_PX,
        color="k",
    )
    key = _key_length(longest)
    # Bottom right, inside the image: the floor's flow leaves that corner empty.
    ax.quiverkey(
        q, 0.8, 0.06, key, f"{key:g} {FLOW_UNIT}", labelpos="W", fontproperties={"size": 7}
    )
    ax.scatter(centers[:, 0], centers[:, 1], s=4, c="grey")
    ax.set_xlim(0, IMAGE_PX[0])
    ax.set_ylim(IMAGE_PX[1], 0)
    ax.set_aspect("equal")
    ax.set_xlabel("image x [px]")
    ax.set_ylabel("image y [px] (down)")
    ax.set_title(title, fontsize=9, loc="left")
    return q


def _component_names(stage_one: StageOne) -> dict[int, str]:
    rotation = stage_one.rotation_component
    return {rotation: "rotation", 1 - rotation: "translation"}


def _flows_figure(basis: MotionBasis) -> Figure:
    fig, axes = plt.subplots(1, 2, figsize=(9, 3.6))
    flows = {a: basis.flows_px[basis.actions.index(a)].reshape(-1, 2) for a in FLOW_ACTIONS}
    longest = _longest(*flows.values())
    for ax, action in zip(axes, FLOW_ACTIONS, strict=True):
        title = f"action {basis.actions.index(action) + 1}: {action}\n({action_meaning(action)})"
        _quiver(ax, basis.centers_px, flows[action], title, longest)
    fig.suptitle("Averaged floor flows (LMedS)")
    return fig


def _delta_error_figure(basis: MotionBasis) -> Figure:
    fig, ax = plt.subplots(figsize=(4.8, 3.4))
    k_values = np.arange(1, min(10, len(basis.error_px)) + 1)
    ax.bar(k_values, basis.delta_error_px[: len(k_values)], color="tab:blue")
    ax.axhline(1.0, color="tab:red", ls="--", label="1 px: components above it are kept")
    ax.set_xticks(k_values)
    ax.set_xlabel("K (principal components kept)")
    ax.set_ylabel("ΔE(K) [px per window per frame]")
    ax.set_title(f"ΔE(K): K = {basis.k} kept")
    ax.legend(fontsize=8)
    return fig


def _components_figure(stage_one: StageOne) -> Figure:
    basis = stage_one.basis
    names = _component_names(stage_one)
    fig, axes = plt.subplots(1, 2, figsize=(9, 3.6))
    # e_k · s_k / √25: the flow of an action whose coefficient is the RMS over the actions.
    fields = [
        basis.components[k].reshape(-1, 2)
        * basis.singular_values[k]
        / math.sqrt(len(basis.actions))
        for k in range(2)
    ]
    longest = _longest(*fields)
    for k, ax in enumerate(axes):
        _quiver(ax, basis.centers_px, fields[k], f"component {k + 1} ({names[k]})", longest)
    fig.suptitle("Principal components of the 25 averaged flows, at their RMS coefficient")
    return fig


def _actions_figure(stage_one: StageOne) -> Figure:
    basis = stage_one.basis
    names = _component_names(stage_one)
    fig, ax = plt.subplots(figsize=(5.4, 4.4))
    a = basis.coefficients[:, :2]
    labels = action_categories(a)
    for category in sorted(set(labels.tolist())):
        mine = labels == category
        colour = plt.get_cmap("tab10")(category)
        ax.scatter(a[mine, 0], a[mine, 1], color=colour, s=60, label=f"category {category + 1}")
    for i, (x, y) in enumerate(a):
        ax.annotate(str(i + 1), (x, y), fontsize=7, xytext=(3, 3), textcoords="offset points")
    ax.set_xlabel(f"a1, on component 1 ({names[0]}) [{FLOW_UNIT}]")
    ax.set_ylabel(f"a2, on component 2 ({names[1]}) [{FLOW_UNIT}]")
    ax.set_title("The 25 actions in (a1, a2) and their 4 categories")
    ax.legend(fontsize=7, loc="best")
    return fig


def _running(values: np.ndarray, window: int) -> np.ndarray:
    """Centred running mean over the episodes there are (the ends are not padded with zeros,
    which would show a fall that did not happen)."""
    kernel = np.ones(window)
    sums = np.convolve(values, kernel, mode="same")
    return sums / np.convolve(np.ones_like(values), kernel, mode="same")


def _learning_figure(episodes: list[Episode]) -> Figure:
    fig, ax = plt.subplots(figsize=(6.4, 3.4))
    steps = np.array([e.actions for e in episodes], dtype=float)
    ended = np.array([e.touched or e.outcome == "robot_end" for e in episodes], dtype=float)
    window = max(1, len(episodes) // 10)
    ax.plot(steps, ".", color="grey", label="actions in the episode")
    ax.plot(_running(steps, window), color="tab:blue", label=f"running mean of {window}")
    ax2 = ax.twinx()
    ax2.plot(_running(ended, window), color="tab:green", label="ended at the target")
    ax2.set_ylim(0, 1.05)
    ax.set_xlabel("learning episode (the start's distance and time limit grow)")
    ax.set_ylabel(f"actions per episode ({ACTION_S:g} s each)")
    ax2.set_ylabel(f"share ended at the target\n(running mean of {window})", color="tab:green")
    ax.set_title("Stage 2: pursuit learning")
    lines = ax.get_legend_handles_labels()
    more = ax2.get_legend_handles_labels()
    # Below the axes: inside, the twin's line would cross it.
    ax2.legend(
        lines[0] + more[0],
        lines[1] + more[1],
        loc="upper center",
        bbox_to_anchor=(0.5, -0.2),
        ncol=3,
        fontsize=7,
    )
    return fig


def _episode_state(e: Episode) -> tuple[str, str]:
    """(colour, words) of a coordination episode's outcome, as its panel shows it."""
    if e.collided:
        hit = " and ".join(e.collided_with) or "an obstacle"
        return "tab:red", f"hit {hit}" + (", reached" if e.touched else "")
    if e.touched:
        return "tab:green", "reached"
    return "tab:gray", "out of time"


def _shuttle_path(x: float, y: float, heading: float) -> tuple[tuple[float, float], ...]:
    return (
        (x, y),
        (x + SHUTTLE_TRAVEL_M * math.cos(heading), y + SHUTTLE_TRAVEL_M * math.sin(heading)),
    )


def _extent(episodes: list[Episode]) -> tuple[tuple[float, float], tuple[float, float]]:
    """The part of the field the episodes used (paths, obstacles, target), 0.25 m around."""
    points = [TARGET.xy_m]
    for e in episodes:
        points.extend((float(p[0]), float(p[1])) for p in e.trajectory_xy_m)
        for x, y, speed, heading in e.obstacles.values():
            points.extend(_shuttle_path(x, y, heading) if speed > 0 else [(x, y)])
    xy = np.array(points, dtype=float)
    low, high = xy.min(axis=0) - 0.25, xy.max(axis=0) + 0.25
    half = np.array(FIELD_HALF_M)
    low, high = np.maximum(low, -half), np.minimum(high, half)
    return (float(low[0]), float(high[0])), (float(low[1]), float(high[1]))


def _draw_episode(ax: plt.Axes, n: int, e: Episode) -> None:
    ax.add_patch(plt.Circle(TARGET.xy_m, TARGET.radius_m, color="tab:blue"))
    for name, (x, y, speed, heading) in e.obstacles.items():
        size = (SHUTTLE if name == "shuttle" else BOX).size_m
        corner = (x - size[0] / 2, y - size[1] / 2)
        if speed > 0:
            (x0, y0), (x1, y1) = _shuttle_path(x, y, heading)
            ax.plot([x0, x1], [y0, y1], color="orange", lw=5, alpha=0.35, solid_capstyle="butt")
            ax.add_patch(plt.Rectangle(corner, size[0], size[1], color="orange", alpha=0.8))
        else:
            ax.add_patch(plt.Rectangle(corner, size[0], size[1], color="tab:red", alpha=0.6))
    colour, words = _episode_state(e)
    xy = np.array(e.trajectory_xy_m, dtype=float).reshape(-1, 2)
    if len(xy):
        ax.plot(xy[:, 0], xy[:, 1], color=colour, lw=1.2)
        ax.plot(*xy[0], "o", color=colour, ms=4)
    ax.set_title(f"{n}. {words} ({e.sim_s:.0f} s)", fontsize=8, color=colour)
    ax.set_aspect("equal")
    ax.tick_params(labelsize=7)


def _trajectories_figure(episodes: list[Episode], shuttle_m_s: float) -> Figure:
    columns = 5
    rows = max(1, math.ceil(len(episodes) / columns))
    (x0, x1), (y0, y1) = _extent(episodes) if episodes else ((-2.5, 2.5), (-2.5, 2.5))
    width = 2.3 * columns
    height = 2.3 * rows * (y1 - y0) / max(x1 - x0, 1e-6) + 0.9
    fig, axes = plt.subplots(
        rows, columns, figsize=(width, height), sharex=True, sharey=True, squeeze=False
    )
    for i, ax in enumerate(axes.flat):
        if i < len(episodes):
            _draw_episode(ax, i + 1, episodes[i])
        else:
            ax.set_axis_off()
    axes[0, 0].set_xlim(x0, x1)
    axes[0, 0].set_ylim(y0, y1)
    fig.supxlabel("x [m] (world frame; one scale in every panel)")
    fig.supylabel("y [m]")
    fig.suptitle(
        f"Coordination episodes: target blue, box red, shuttle's beat orange "
        f"({shuttle_m_s:g} m/s); path green reached, red collided, grey out of time",
        fontsize=10,
    )
    fig.tight_layout()
    return fig


def draw(results: SketchResults) -> dict[str, Figure]:
    """Every figure of the report, by name (see :data:`FIGURES`), left open for the caller."""
    basis = results.stage_one.basis
    return {
        "flows": _flows_figure(basis),
        "delta_error": _delta_error_figure(basis),
        "components": _components_figure(results.stage_one),
        "actions": _actions_figure(results.stage_one),
        "learning": _learning_figure(results.pursuit_learning),
        "trajectories": _trajectories_figure(
            results.evaluation.get("coordination", []), results.shuttle_m_s
        ),
    }


def figures(results: SketchResults, folder: Path) -> dict[str, Path]:
    """Write every figure into ``folder``; returns name → path."""
    paths = {name: folder / file for name, file in FIGURES.items()}
    for name, fig in draw(results).items():
        fig.savefig(paths[name], dpi=110, bbox_inches="tight")
        plt.close(fig)
    return paths


def captions(results: SketchResults) -> dict[str, tuple[str, str]]:
    """(title, caption) per figure: what it shows, what to look for, which paper figure."""
    s1 = results.stage_one
    basis = s1.basis
    names = _component_names(s1)
    first, second = (basis.actions.index(a) + 1 for a in FLOW_ACTIONS)
    coordination = results.evaluation.get("coordination", [])
    return {
        "flows": (
            "Averaged floor flows — the paper's Fig. 2",
            f"The floor's optical flow at the camera's 7×7 windows ({IMAGE_PX[0]}×{IMAGE_PX[1]} "
            f"px image) for "
            f"action {first} (`{FLOW_ACTIONS[0]}`, {action_meaning(FLOW_ACTIONS[0])}) and "
            f"action {second} (`{FLOW_ACTIONS[1]}`, {action_meaning(FLOW_ACTIONS[1])}), each "
            f"the least-median-of-squares mean of its samples in stage 1's wander; arrows in "
            f"{FLOW_UNIT} (a frame is {FRAME_S:g} s), the key gives the scale. Look for: "
            f"backing up moves the floor up the image, away from the robot; driving forward "
            f"while turning right moves it down and to the left. A grey dot without an arrow "
            f"is a window that never matched.",
        ),
        "delta_error": (
            "ΔE(K) — the paper's Fig. 3",
            "How much the mean reconstruction error per window of the 25 averaged flows falls "
            "when the K-th principal component is added (px per window per frame). K is the "
            "last K whose ΔE(K) is at least 1 px (the red line). Look for: two bars above the "
            f"line (a rotation and a translation) and the rest near zero; this run kept "
            f"K = {basis.k}.",
        ),
        "components": (
            "Principal components — the paper's Fig. 4",
            f"The first two principal components of the 25 averaged flows (rows of Eᵀ in the "
            f"SVD P = U S Eᵀ), each drawn as the flow of an action whose coefficient on it is "
            f"the RMS over the actions (e_k · s_k / 5, in {FLOW_UNIT}). Look for: one is a "
            f"rotation (the floor sweeps sideways) and one a translation (the floor flows up "
            f"or down the image and fans out). Here component {s1.rotation_component + 1} is "
            f"the {names[s1.rotation_component]}: |corr| with the true yaw rate "
            f"{s1.corr_rotation:.3f}, of the other with the true forward speed "
            f"{s1.corr_translation:.3f}.",
        ),
        "actions": (
            "The actions in (a1, a2) — the paper's Fig. 5 and Fig. 7b",
            f"Each of the 25 actions at its coefficients on the two components "
            f"(a^i_k = u_ik s_k, in {FLOW_UNIT}), labelled with its number (see Actions "
            f"below) and coloured by its k-means category (4 categories, the paper's §4.3). "
            f"Look for: the wheel speeds' 5×5 grid again, one axis ordering the actions by "
            f"turning and the other by driving, with standing still (13, `st_st`) at the "
            f"origin. Avoidance takes an action outside the tracking action's category.",
        ),
        "learning": (
            "Pursuit learning — no paper figure (this run's stage 2)",
            f"Per learning episode, the actions it took (grey dots, {ACTION_S:g} s each, left "
            f"axis) and their running mean (blue), and the running share of episodes that "
            f"ended at the target, as the referee or the robot's own camera saw it (green, "
            f"right axis). The starts begin next to the target and grow to the evaluation's "
            f"range (up to 2.5 m, any heading), and so do the time limits. Look for: the "
            f"share staying high as the starts grow harder, and the actions per episode "
            f"growing with the distance.",
        ),
        "trajectories": (
            "Coordination trajectories — no paper figure (this run's stage 4)",
            f"One panel per coordination evaluation episode ({len(coordination)}), all on "
            f"one scale in metres (world frame, zoomed to the part of the "
            f"{2 * FIELD_HALF_M[0]:g} m × {2 * FIELD_HALF_M[1]:g} m field the episodes used). "
            f"The robot starts at the dot; the blue disc is the target, the red square the "
            f"box, the orange band the shuttle's beat (back and forth at "
            f"{results.shuttle_m_s:g} m/s, from the orange square). Path and title: green "
            f"reached the target without a collision, red collided (with what), grey ran out "
            f"of time; the title gives the episode's length in simulated seconds. Look for: "
            f"paths bending around the box and waiting for or passing behind the shuttle.",
        ),
    }


def actions_table() -> list[str]:
    """The 25 actions spelled out once, as markdown: left wheel by row, right by column."""
    levels = list(WHEEL_LEVELS)
    header = "| left \\ right | " + " | ".join(f"{lv} ({WHEEL_LEVELS[lv]})" for lv in levels)
    rows = [
        f"| **{left}** ({WHEEL_LEVELS[left]}) | "
        + " | ".join(f"{5 * i + j + 1}: `{left}_{right}`" for j, right in enumerate(levels))
        + " |"
        for i, left in enumerate(levels)
    ]
    return [
        f"The robot's 25 actions are pairs of wheel speeds, left × right, each wheel in "
        f"{{{', '.join(f'{lv} {m}' for lv, m in WHEEL_LEVELS.items())}}}; an action is "
        f"named `<left>_<right>` and lasts {ACTION_S:g} s. `qb_qb` drives both wheels quick "
        f"back, `qf_sf` the left quick forward and the right slow forward (forward, turning "
        f"right). Numbers as in the paper:",
        "",
        header + " |",
        "| --- " * (len(levels) + 1) + "|",
        *rows,
    ]


class GoalRow(NamedTuple):
    """One row of the report's goals table."""

    goal: str
    measured: str
    five_seeds: str
    met: str
    reading: str
    """What to expect: this run against the five seeds, and whether the design meets it."""


def _met(ran: bool, ok: bool) -> str:
    return ("yes" if ok else "**no**") if ran else "not run"


def reading(goal: Goal, measured: float, ran: bool = True, episodes: int | None = None) -> str:
    """This run's measurement against the five-seed benchmark, and whether the design meets
    the goal there, so one unlucky run reads as such."""
    if not ran:
        return "not run in this run"
    ref = goal.five_seeds
    if ref is None:
        return "not measured over five seeds" + (f" ({goal.note})" if goal.note else "")
    inside = ref.low - 1e-9 <= measured <= ref.high + 1e-9
    if inside:
        where = "this run is typical of the five seeds"
    elif goal.comparison == "==":
        where = "this run is unlike all five seeds"
    elif (measured > ref.high) == goal.higher_is_better:
        where = "this run is better than all five seeds"
    else:
        where = "this run is worse than all five seeds"
    if ref.mean is not None:
        design_meets, how = goal.met(ref.mean), "on average"
    else:
        design_meets, how = goal.met(ref.low) and goal.met(ref.high), "on every seed"
    if not design_meets:
        design = f"the goal is not met by the design ({RESULTS_DOC})"
    elif goal.met(measured):
        design = f"the design meets the goal {how}"
    elif inside:
        design = f"the design meets the goal {how}, and some seeds miss it too"
    else:
        design = (
            f"the design meets the goal {how}: this run is unlucky, or something changed "
            "since the benchmark"
        )
    text = f"{where}; {design}"
    if episodes:
        text += f"; one episode is {1 / episodes:.2f} of {episodes}"
    return text


def goal_rows(summary: dict[str, Any]) -> list[GoalRow]:
    """Per goal of the motion sketch's issue: the goal, this run's figure, the five-seed
    benchmark's, whether it is met ("not run" where the evaluation left the part out) and
    what to expect. Why in the report: one run's figures alone read as a verdict."""
    svd, pursuit, coordination = summary["svd"], summary["pursuit"], summary["coordination"]
    g = SKETCH_GOALS

    def goal(text: str, name: str) -> str:
        reproduces = g[name].reproduces
        return f"{text} ({reproduces})" if reproduces else text

    def five(name: str) -> str:
        ref, note = g[name].five_seeds, g[name].note
        if ref is None:
            return "not measured"
        return f"{ref} ({note})" if note else str(ref)

    corr = min(svd["corr_rotation"], svd["corr_translation"])
    shuttle_m_s = summary["shuttle_m_s"]
    moving = f"the shuttle at {shuttle_m_s:g} m/s"
    ran = {"pursuit": pursuit["episodes"] > 0, "coordination": coordination["episodes"] > 0}
    success, collisions = coordination["success_rate"], coordination["collision_rate"]
    n_coordination = coordination["episodes"]
    # The five seeds met the world's shuttle speed; at another the reference does not apply.
    same_shuttle = math.isclose(shuttle_m_s, SHUTTLE_M_S)

    def coordination_row(name: str, what: str, measured: float, extra: str) -> GoalRow:
        five_seeds = five(name) if same_shuttle else f"measured at {SHUTTLE_M_S:g} m/s only"
        how = (
            reading(g[name], measured, ran["coordination"], n_coordination)
            if same_shuttle
            else "no five-seed figure at this shuttle speed"
        )
        return GoalRow(
            goal(f"coordination ({moving}): {what} {g[name]}", name),
            f"{measured:.2f} of {n_coordination}{extra}",
            five_seeds,
            _met(ran["coordination"], g[name].met(measured)),
            how,
        )

    return [
        GoalRow(
            goal(f"stage 1: K {g['basis_k']}", "basis_k"),
            f"K = {svd['K']}",
            five("basis_k"),
            _met(True, g["basis_k"].met(svd["K"])),
            reading(g["basis_k"], svd["K"]),
        ),
        GoalRow(
            # pipes escaped: a markdown table cell
            goal(f"stage 1: both \\|corr\\| {g['basis_corr']}", "basis_corr"),
            f"{svd['corr_rotation']:.3f} / {svd['corr_translation']:.3f} (rotation / translation)",
            five("basis_corr"),
            _met(True, g["basis_corr"].met(corr)),
            reading(g["basis_corr"], corr),
        ),
        GoalRow(
            goal(
                f"pursuit success {g['pursuit_success']} within {Budget.pursuit_eval_s:g} s",
                "pursuit_success",
            ),
            f"{pursuit['success_rate']:.2f} of {pursuit['episodes']}",
            five("pursuit_success"),
            _met(ran["pursuit"], g["pursuit_success"].met(pursuit["success_rate"])),
            reading(
                g["pursuit_success"], pursuit["success_rate"], ran["pursuit"], pursuit["episodes"]
            ),
        ),
        coordination_row("coordination_success", "success", success, ""),
        coordination_row(
            "coordination_collisions",
            "collisions",
            collisions,
            f" (with under {REACT_S:g} s in view: {coordination['collisions_unseen']:.2f})",
        ),
        GoalRow(
            goal(
                f"learned from scratch in under {g['learn_wall_s'].threshold / 60:g} minutes",
                "learn_wall_s",
            ),
            f"{summary['learn_wall_s']:.0f} s",
            five("learn_wall_s"),
            _met(True, g["learn_wall_s"].met(summary["learn_wall_s"])),
            reading(g["learn_wall_s"], summary["learn_wall_s"]),
        ),
    ]


def goals_table(summary: dict[str, Any]) -> list[str]:
    """The goals section's markdown lines: the table and where its reference comes from."""
    return [
        "| goal | this run | five seeds | met | what to expect |",
        "| --- | --- | --- | --- | --- |",
        *[f"| {' | '.join(row)} |" for row in goal_rows(summary)],
        "",
        f"Five seeds: `{FIVE_SEEDS_COMMAND}` (seeds 0–4 learned from scratch in process, "
        f"{FIVE_SEEDS_EPISODES} evaluation episodes each on their own unseen starts; README, "
        f'"Goals and results"). One run\'s rates move with its seed and episode count; '
        f"compare with the five-seed range before reading a **no** as a fault. Why the design "
        f'misses coordination: `{RESULTS_DOC}`, "{RESULTS_SECTION}".',
    ]


def write(results: SketchResults, folder: Path, seed: int, command: str) -> dict[str, object]:
    """report.md, report.json and the figures; returns the summary."""
    folder.mkdir(parents=True, exist_ok=True)
    save_json(results, folder / "report.json")
    paths = figures(results, folder)
    summary = results.summary()
    titled = captions(results)
    files = {
        "episodes.jsonl": "`episodes.jsonl` (one line per episode)",
        "models": "`models/` (the model store)",
        "services.log": "`services.log` (the services' output)",
    }
    beside = ["`report.json` (the summary and every episode)"]
    beside += [text for name, text in files.items() if (folder / name).exists()]
    lines = [
        f"# Motion sketch run (seed {seed})",
        "",
        f"Command: `{command}`",
        "",
        "Stage 1 wandered to learn the floor-flow basis, stage 2 learned pursuit, stage 3 "
        "obstacle tracking; then pursuit, avoidance and coordination (stage 4) were evaluated "
        "from unseen random starts, with random actions and pursuit alone as baselines. "
        f"Beside this report: {', '.join(beside)}.",
        "",
        "## Goals",
        "",
        *goals_table(summary),
        "",
        "## Actions",
        "",
        *actions_table(),
        "",
        "## Figures",
        "",
    ]
    for name, path in paths.items():
        title, caption = titled[name]
        lines += [f"### {title}", "", f"![{title}]({path.name})", "", caption, ""]
    lines += ["## Summary", "", "```json", json.dumps(summary, indent=1), "```", ""]
    (folder / "report.md").write_text("\n".join(lines))
    return summary


def load(folder: Path) -> SketchResults:
    """A finished run's results from its report.json and stored basis, to draw its report
    again; the true motion of stage 1's check is not stored (NaN)."""
    data = json.loads((folder / "report.json").read_text())
    summary, episodes = data["summary"], data["episodes"]
    basis = ModelStore(folder / "models").latest(ROBOT, BASIS_MODEL, MotionBasis.from_bytes)
    if basis is None:
        raise FileNotFoundError(f"{folder} has no {BASIS_MODEL} model")
    svd = summary["svd"]
    unknown = np.full(len(basis.actions), np.nan)
    stage_one = StageOne(
        basis,
        unknown,
        unknown,
        svd["corr_rotation"],
        svd["corr_translation"],
        svd["rotation_component"] - 1,
    )

    def read(name: str) -> list[Episode]:
        return [Episode(**e) for e in episodes.get(name, [])]

    learning = ("pursuit_learning", "tracking_learning")
    return SketchResults(
        stage_one,
        pursuit_learning=read("pursuit_learning"),
        tracking_learning=read("tracking_learning"),
        evaluation={name: read(name) for name in episodes if name not in learning},
        learn_wall_s=summary["learn_wall_s"],
        wall_s=summary["wall_s"],
        shuttle_m_s=summary["shuttle_m_s"],
        restarts=summary.get("restarts", {}),
    )
