"""report.md, report.json and the figures of a sketch run, like the paper's Figs. 2–5 and 7b."""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from orchestrator.goals import SKETCH_GOALS
from orchestrator.sketch.layout import BOX, FIELD_HALF_M, TARGET
from orchestrator.sketch.phases import SHUTTLE_TRAVEL_M, Budget, SketchResults, save_json
from orchestrator.sketch.sight import REACT_S
from services.qlearner.actions import action_categories

FIGURES = {
    "flows": "fig2_averaged_flows.png",
    "delta_error": "fig3_delta_error.png",
    "components": "fig4_principal_components.png",
    "actions": "fig5_action_space.png",
    "learning": "pursuit_learning_curve.png",
    "trajectories": "trajectories.png",
}


def _quiver(ax: plt.Axes, centers: np.ndarray, flow: np.ndarray, title: str) -> None:
    ax.quiver(centers[:, 0], centers[:, 1], flow[:, 0], flow[:, 1], angles="xy", color="k")
    ax.scatter(centers[:, 0], centers[:, 1], s=4, c="grey")
    ax.set_xlim(0, 160)
    ax.set_ylim(120, 0)
    ax.set_aspect("equal")
    ax.set_title(title, fontsize=9)


def figures(results: SketchResults, folder: Path) -> dict[str, Path]:
    """Write every figure into ``folder``; returns name → path."""
    basis = results.stage_one.basis
    centers = basis.centers_px
    paths = {name: folder / file for name, file in FIGURES.items()}

    fig, axes = plt.subplots(1, 2, figsize=(8, 3.2))
    for ax, action in zip(axes, ("qb_qb", "qf_sf"), strict=True):
        i = basis.actions.index(action)
        _quiver(ax, centers, basis.flows_px[i].reshape(-1, 2), f"action {i + 1} ({action})")
    fig.suptitle("Averaged floor flows (LMedS), pixels per frame")
    fig.savefig(paths["flows"], dpi=110, bbox_inches="tight")
    plt.close(fig)

    fig, ax = plt.subplots(figsize=(4.5, 3.2))
    k_values = np.arange(1, min(10, len(basis.error_px)) + 1)
    ax.bar(k_values, basis.delta_error_px[: len(k_values)], color="tab:blue")
    ax.axhline(1.0, color="tab:red", ls="--", label="1 pixel")
    ax.set_xlabel("K")
    ax.set_ylabel("ΔE(K) [px per window]")
    ax.set_title(f"ΔE(K): K = {basis.k} kept")
    ax.legend()
    fig.savefig(paths["delta_error"], dpi=110, bbox_inches="tight")
    plt.close(fig)

    fig, axes = plt.subplots(1, 2, figsize=(8, 3.2))
    names = {results.stage_one.rotation_component: "rotation"}
    names[1 - results.stage_one.rotation_component] = "translation"
    for k, ax in enumerate(axes):
        field = basis.components[k].reshape(-1, 2) * basis.singular_values[k] / 5.0
        _quiver(ax, centers, field, f"principal component {k + 1} ({names[k]})")
    fig.savefig(paths["components"], dpi=110, bbox_inches="tight")
    plt.close(fig)

    fig, ax = plt.subplots(figsize=(5, 4.2))
    a = basis.coefficients[:, :2]
    labels = action_categories(a)
    ax.scatter(a[:, 0], a[:, 1], c=labels, cmap="tab10", s=60, vmin=0, vmax=9)
    for i, (x, y) in enumerate(a):
        ax.annotate(str(i + 1), (x, y), fontsize=7, xytext=(3, 3), textcoords="offset points")
    ax.set_xlabel("a1")
    ax.set_ylabel("a2")
    ax.set_title("Actions in (a1, a2) and their 4 categories")
    fig.savefig(paths["actions"], dpi=110, bbox_inches="tight")
    plt.close(fig)

    fig, ax = plt.subplots(figsize=(6, 3.2))
    episodes = results.pursuit_learning
    steps = np.array([e.actions for e in episodes], dtype=float)
    success = np.array([e.touched or e.outcome == "robot_end" for e in episodes], dtype=float)
    window = max(1, len(episodes) // 10)
    kernel = np.ones(window) / window
    ax.plot(steps, ".", color="grey", label="actions per episode")
    ax.plot(np.convolve(steps, kernel, mode="same"), color="tab:blue", label=f"mean of {window}")
    ax2 = ax.twinx()
    ax2.plot(np.convolve(success, kernel, mode="same"), color="tab:green", label="touch rate")
    ax2.set_ylim(0, 1.05)
    ax.set_xlabel("learning episode (start distance grows)")
    ax.set_ylabel("actions")
    ax2.set_ylabel("touch rate", color="tab:green")
    ax.set_title("Stage 2: pursuit learning")
    ax.legend(loc="upper left", fontsize=8)
    fig.savefig(paths["learning"], dpi=110, bbox_inches="tight")
    plt.close(fig)

    fig, ax = plt.subplots(figsize=(5.5, 5.5))
    ax.add_patch(plt.Circle(TARGET.xy_m, TARGET.radius_m, color="tab:blue", label="target"))
    for i, e in enumerate(results.evaluation.get("coordination", [])[:8]):
        xy = np.array(e.trajectory_xy_m)
        if len(xy) == 0:
            continue
        colour = "tab:green" if e.touched and not e.collided else "tab:red"
        ax.plot(xy[:, 0], xy[:, 1], color=colour, lw=1.2, label="robot" if i == 0 else None)
        ax.plot(*xy[0], "o", color=colour, ms=4)
        for x, y, speed, heading in e.obstacles.values():
            if speed > 0:
                end = (
                    x + SHUTTLE_TRAVEL_M * math.cos(heading),
                    y + SHUTTLE_TRAVEL_M * math.sin(heading),
                )
                ax.plot([x, end[0]], [y, end[1]], color="orange", lw=3, alpha=0.4)
            else:
                w, h = BOX.size_m[:2]
                corner = (x - w / 2, y - h / 2)
                ax.add_patch(plt.Rectangle(corner, w, h, color="tab:red", alpha=0.5))
    ax.set_xlim(-FIELD_HALF_M[0], FIELD_HALF_M[0])
    ax.set_ylim(-FIELD_HALF_M[1], FIELD_HALF_M[1])
    ax.set_aspect("equal")
    ax.set_title(
        "Coordination: trajectories (green reached, red failed)\nboxes red, shuttle paths orange"
    )
    fig.savefig(paths["trajectories"], dpi=110, bbox_inches="tight")
    plt.close(fig)
    return paths


def goal_rows(summary: dict[str, Any]) -> list[tuple[str, str, str]]:
    """(goal, measured, met) per goal of the motion sketch's issue, from the eval summary;
    "not run" where the evaluation left the part out. Why in the report: the summary's JSON
    alone leaves the reader to look each threshold up."""
    svd, pursuit, coordination = summary["svd"], summary["pursuit"], summary["coordination"]
    g = SKETCH_GOALS

    def met(ran: bool, ok: bool) -> str:
        return ("yes" if ok else "**no**") if ran else "not run"

    def goal(text: str, name: str) -> str:
        reproduces = g[name].reproduces
        return f"{text} ({reproduces})" if reproduces else text

    corr = min(svd["corr_rotation"], svd["corr_translation"])
    moving = f"the shuttle at {summary['shuttle_m_s']:g} m/s"
    success, collisions = g["coordination_success"], g["coordination_collisions"]
    return [
        (
            # pipes escaped: a markdown table cell
            goal(f"stage 1: K {g['basis_k']}, both \\|corr\\| {g['basis_corr']}", "basis_k"),
            f"K = {svd['K']}, {svd['corr_rotation']:.3f} / {svd['corr_translation']:.3f}",
            met(True, g["basis_k"].met(svd["K"]) and g["basis_corr"].met(corr)),
        ),
        (
            goal(
                f"pursuit success {g['pursuit_success']} within {Budget.pursuit_eval_s:g} s",
                "pursuit_success",
            ),
            f"{pursuit['success_rate']:.2f} of {pursuit['episodes']}",
            met(pursuit["episodes"] > 0, g["pursuit_success"].met(pursuit["success_rate"])),
        ),
        (
            goal(
                f"coordination ({moving}): success {success}, collisions {collisions}",
                "coordination_success",
            ),
            f"{coordination['success_rate']:.2f} / {coordination['collision_rate']:.2f} of "
            f"{coordination['episodes']} (collided with under {REACT_S:g} s in view: "
            f"{coordination['collisions_unseen']:.2f})",
            met(
                coordination["episodes"] > 0,
                success.met(coordination["success_rate"])
                and collisions.met(coordination["collision_rate"]),
            ),
        ),
        (
            goal(
                f"learned from scratch in under {g['learn_wall_s'].threshold / 60:g} minutes",
                "learn_wall_s",
            ),
            f"{summary['learn_wall_s']:.0f} s",
            met(True, g["learn_wall_s"].met(summary["learn_wall_s"])),
        ),
    ]


def write(results: SketchResults, folder: Path, seed: int, command: str) -> dict[str, object]:
    """report.md, report.json and the figures; returns the summary."""
    folder.mkdir(parents=True, exist_ok=True)
    save_json(results, folder / "report.json")
    paths = figures(results, folder)
    summary = results.summary()
    lines = [
        f"# Motion sketch run (seed {seed})",
        "",
        f"Command: `{command}`",
        "",
        "## Goals",
        "",
        "| goal | measured | met |",
        "| --- | --- | --- |",
        *[f"| {goal} | {measured} | {ok} |" for goal, measured, ok in goal_rows(summary)],
        "",
        "## Summary",
        "",
        "```json",
        json.dumps(summary, indent=1),
        "```",
        "",
        "## Figures",
        "",
        *[f"![{name}]({path.name})" for name, path in paths.items()],
        "",
    ]
    (folder / "report.md").write_text("\n".join(lines))
    return summary
