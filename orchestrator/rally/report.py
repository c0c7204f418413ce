"""The rally's report: report.json, report.md and its figures (a top view of the ball's path,
the modules' timeline of both robots, the kick errors and trap predictions in play, each
robot's camera at a kick and a trap) and the overview video of the first round trips."""

from __future__ import annotations

import json
from collections.abc import Mapping
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from orchestrator.provenance import provenance
from orchestrator.rally import media
from orchestrator.rally.experiment import Play
from orchestrator.rally.referee import NEAR_FOOT_M
from schemas.modules import timeline_row, timeline_rows
from sim.world import load_world


def top_view(play: Play, path: Path) -> None:
    """The ball's and both robots' paths (their feet's middle) over the whole rally on the
    field, where each robot started, where each kicked ball came to rest."""
    sx, sy = load_world("pass").field.size_m
    fig, ax = plt.subplots(figsize=(7, 5))
    xy = np.array([(x, y) for _, x, y in play.rally.path]).reshape(-1, 2)
    if len(xy):
        ax.plot(xy[:, 0], xy[:, 1], "-", color="tab:gray", lw=0.8, label="ball")
    for i, robot in enumerate(play.rally.robots):
        walked = np.array(play.rally.robot_paths.get(robot, [])).reshape(-1, 2)
        ax.plot(walked[:, 0], walked[:, 1], "-", color=f"C{i}", lw=0.6, alpha=0.7, label=robot)
        if len(walked):
            ax.plot(*walked[0], "s", color=f"C{i}", ms=10)
    for p in play.rally.passes:
        if p.rest_s:
            at = next(((x, y) for t, x, y in play.rally.path if t >= p.rest_s), None)
            if at is not None:
                ax.plot(*at, "o" if p.clean else "x", color="k", ms=5)
    ax.set_xlim(-sx / 2, sx / 2)
    ax.set_ylim(-sy / 2, sy / 2)
    ax.set_aspect("equal")
    ax.set_title(
        "the ball and the robots over the rally (o: at rest by the receiver, x: not)", fontsize=9
    )
    ax.legend(fontsize=8, loc="upper right")
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def timeline(play: Play, path: Path) -> None:
    """Each robot's module over sim time, from its behavior states: one row per kind of module
    in the vocabulary (approach, kick, trap, search, back off), whichever module set plays."""
    rows = {name: i for i, name in enumerate(timeline_rows())}
    robots = play.rally.robots
    fig, axes = plt.subplots(len(robots), 1, figsize=(9, 4.5), sharex=True)
    for ax, robot in zip(axes, robots, strict=True):
        states = [s for s in play.timeline if s.robot == robot]
        times = [s.stamp_s for s in states] + [play.sim_s]
        for s, t_end in zip(states, times[1:], strict=True):
            row = rows[timeline_row(s.module)]
            ax.plot([s.stamp_s, t_end], [row, row], f"C{row}", lw=6, solid_capstyle="butt")
        ax.set_yticks(list(rows.values()), list(rows))
        ax.set_ylabel(robot)
    axes[-1].set_xlabel("sim time [s]")
    fig.suptitle("modules of both robots through the rally", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def in_play(play: Play, path: Path) -> None:
    """Left: where each kicked ball came to rest from the receiver's sole, pass by pass. Right:
    each robot's trap predictions (time left until the ball reaches its feet) and its traps."""
    fig, (kicks, traps) = plt.subplots(1, 2, figsize=(10, 3.6))
    for robot, colour in zip(play.rally.robots, ("tab:blue", "tab:orange"), strict=True):
        judged = [(i, p) for i, p in enumerate(play.rally.passes) if p.kicker == robot]
        rested = [
            (i, p.rest_from_receiver_m) for i, p in judged if np.isfinite(p.rest_from_receiver_m)
        ]
        if rested:
            x, y = zip(*rested, strict=True)
            kicks.bar(x, y, color=colour, label=f"kicked by {robot}")
        mine = [d for d in play.decisions if d.robot == robot and timeline_row(d.module) == "trap"]
        predicted = [
            (d.stamp_s, d.values["time_left_s"]) for d in mine if "time_left_s" in d.values
        ]
        if predicted:
            t, left = zip(*predicted, strict=True)
            traps.plot(t, left, ".", ms=3, color=colour, label=f"{robot}: predicted time left")
        for d in mine:
            if d.chosen:  # the trap starts
                traps.axvline(d.stamp_s, color=colour, lw=0.6, ls="--")
    kicks.axhline(NEAR_FOOT_M, color="k", lw=0.8, ls=":", label="clean within")
    kicks.set_xlabel("kick")
    kicks.set_ylabel("ball at rest from the receiver's sole [m]")
    kicks.legend(fontsize=7)
    traps.set_xlabel("sim time [s] (dashed: a trap)")
    traps.set_ylabel("predicted time left [s]")
    traps.set_ylim(-0.5, 3.0)
    traps.legend(fontsize=7)
    fig.suptitle("kick errors and trap predictions in play", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def figures(run_dir: Path, play: Play) -> list[str]:
    """Every figure and the video into the run folder; the names written."""
    top_view(play, run_dir / "rally_top_view.png")
    timeline(play, run_dir / "rally_timeline.png")
    in_play(play, run_dir / "rally_in_play.png")
    made = ["rally_top_view.png", "rally_timeline.png", "rally_in_play.png"]
    written = [
        media.camera_shots(play.views, play.rally.robots, run_dir / "rally_cameras.png"),
        media.video(play.views.overview, run_dir / "rally.mp4"),
        media.strip(play.views.overview, run_dir / "rally_strip.png"),
    ]
    return made + [p.name for p in written if p is not None]


def write(run_dir: Path, play: Play, learned: list[dict[str, object]], seed: int) -> Path:
    """report.json and report.md with the figures; the path of report.md."""
    made = figures(run_dir, play)
    summary = play.rally.summary() | {
        "sim_s": round(play.sim_s, 1),
        "wall_s": round(play.wall_s, 1),
        "sim_s_per_wall_s": round(play.sim_s / play.wall_s, 2) if play.wall_s > 0 else None,
    }
    passes = [
        {
            "kicker": p.kicker,
            "receiver": p.receiver,
            "kicked_s": round(p.kicked_s, 2),
            "success": p.success,
            "clean": p.clean,
            "why": p.why,
            "rest_from_receiver_m": None if not p.rest_s else round(p.rest_from_receiver_m, 3),
            "arrival_m_s": None if p.arrival_m_s is None else round(p.arrival_m_s, 3),
            "fastest_near_receiver_m_s": round(p.fastest_near_receiver_m_s, 3),
            "heading_error_rad": _rounded(p.heading_error_rad),
            "lateral_m": _rounded(p.lateral_m),
        }
        for p in play.rally.passes
    ]
    report = {
        "seed": seed,
        "rally": summary,
        "passes": passes,
        "learned": learned,
        "files": made,
        "provenance": provenance(),
    }
    (run_dir / "report.json").write_text(json.dumps(report, indent=1))
    with (run_dir / "decisions.jsonl").open("w") as handle:
        for d in play.decisions:
            row = {"robot": d.robot, "t_s": round(d.stamp_s, 2), "module": d.module}
            row |= {"chosen": d.chosen, "params": d.params, "reason": d.reason}
            handle.write(json.dumps(row) + "\n")
    rows = "\n".join(
        f"| {i + 1} | {p['kicker']} → {p['receiver']} | {p['kicked_s']} | "
        f"{_outcome(p)} | {p['rest_from_receiver_m']} | {p['arrival_m_s']} |"
        for i, p in enumerate(passes)
    )
    pictures = "\n\n".join(
        f"[the video of the first round trips]({name})" if name.endswith(".mp4") else f"![]({name})"
        for name in made
    )
    md = f"""# The face-to-face pass, seed {seed}

Round trips in a row: **{summary["round_trips"]}**; passes {summary["passes"]} of
{summary["kicks"]} kicks ({summary["clean_passes"]} clean: at rest by the receiver's sole);
both robots went for one ball {summary["both_went"]} times; falls {summary["falls"]}; ended by:
{summary["ended_by"]}; {summary["sim_s"]} s of sim time in {summary["wall_s"]} s of wall time
({summary["sim_s_per_wall_s"]} sim s per wall s).

A pass: the other robot kicks the ball next, within 30 s, the kicker not touching it again.

| # | kick | kicked at (sim s) | outcome | at rest from the receiver's sole (m) | arrival (m/s) |
| --- | --- | --- | --- | --- | --- |
{rows}

{pictures}
"""
    path = run_dir / "report.md"
    path.write_text(md)
    return path


def _outcome(row: Mapping[str, object]) -> str:
    if row["success"]:
        return "clean pass" if row["clean"] else "pass"
    return f"failed: {row['why']}" if row["why"] else "open"


def _rounded(value: float | None) -> float | None:
    return None if value is None else round(value, 3)
