"""The rally's report: report.json, report.md and its figures (a top view of the ball's path,
the modules' timeline of both robots)."""

from __future__ import annotations

import json
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from orchestrator.rally.experiment import ROBOTS, Play
from sim.world import load_world

MODULE_ROWS = {"approach": 0, "kick_partner": 1, "trap": 2, "": 3}


def top_view(play: Play, path: Path) -> None:
    """The ball's path over the whole rally on the field, the robots' starts, each pass's end."""
    layout = load_world("pass")
    sx, sy = layout.field.size_m
    fig, ax = plt.subplots(figsize=(7, 5))
    xy = np.array([(x, y) for _, x, y in play.rally.path]).reshape(-1, 2)
    if len(xy):
        ax.plot(xy[:, 0], xy[:, 1], "-", color="tab:orange", lw=0.8, label="ball")
    for placed in layout.robots:
        ax.plot(*placed.xy_m, "s", ms=10, label=placed.name)
    for p in play.rally.passes:
        if p.rest_s:
            at = next(((x, y) for t, x, y in play.rally.path if t >= p.rest_s), None)
            if at is not None:
                ax.plot(*at, "o" if p.success else "x", color="k", ms=5)
    ax.set_xlim(-sx / 2, sx / 2)
    ax.set_ylim(-sy / 2, sy / 2)
    ax.set_aspect("equal")
    ax.set_title("the ball over the rally (o: trapped by the partner, x: not)", fontsize=9)
    ax.legend(fontsize=8, loc="upper right")
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def timeline(play: Play, path: Path) -> None:
    """Each robot's module over sim time, from its behavior states."""
    fig, axes = plt.subplots(len(ROBOTS), 1, figsize=(9, 3.5), sharex=True)
    for ax, robot in zip(axes, ROBOTS, strict=True):
        states = [s for s in play.timeline if s.robot == robot]
        times = [s.stamp_s for s in states] + [play.sim_s]
        for s, t_end in zip(states, times[1:], strict=True):
            row = MODULE_ROWS.get(s.module, 3)
            ax.plot([s.stamp_s, t_end], [row, row], lw=6, solid_capstyle="butt")
        ax.set_yticks(list(MODULE_ROWS.values()), ["approach", "kick", "trap", "stopped"])
        ax.set_ylabel(robot)
    axes[-1].set_xlabel("sim time [s]")
    fig.suptitle("modules of both robots through the rally", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def write(run_dir: Path, play: Play, learned: list[dict[str, object]], seed: int) -> Path:
    """report.json and report.md with the figures; the path of report.md."""
    top_view(play, run_dir / "rally_top_view.png")
    timeline(play, run_dir / "rally_timeline.png")
    summary = play.rally.summary() | {
        "sim_s": round(play.sim_s, 1),
        "wall_s": round(play.wall_s, 1),
    }
    passes = [
        {
            "kicker": p.kicker,
            "receiver": p.receiver,
            "kicked_s": round(p.kicked_s, 2),
            "success": p.success,
            "rest_from_receiver_m": None if not p.rest_s else round(p.rest_from_receiver_m, 3),
            "fastest_near_receiver_m_s": round(p.fastest_near_receiver_m_s, 3),
        }
        for p in play.rally.passes
    ]
    report = {"seed": seed, "rally": summary, "passes": passes, "learned": learned}
    (run_dir / "report.json").write_text(json.dumps(report, indent=1))
    with (run_dir / "decisions.jsonl").open("w") as handle:
        for d in play.decisions:
            row = {"robot": d.robot, "t_s": round(d.stamp_s, 2), "module": d.module}
            row |= {"chosen": d.chosen, "params": d.params, "reason": d.reason}
            handle.write(json.dumps(row) + "\n")
    rows = "\n".join(
        f"| {i + 1} | {p['kicker']} → {p['receiver']} | {p['kicked_s']} | "
        f"{'trapped' if p['success'] else 'not trapped'} | {p['rest_from_receiver_m']} |"
        for i, p in enumerate(passes)
    )
    md = f"""# The face-to-face pass, seed {seed}

Round trips in a row: **{summary["round_trips"]}**; passes {summary["passes"]} of
{summary["kicks"]} kicks; falls {summary["falls"]}; ended by: {summary["ended_by"]};
{summary["sim_s"]} s of sim time in {summary["wall_s"]} s of wall time.

| # | pass | kicked at (sim s) | outcome | ball at rest from the receiver's sole (m) |
| --- | --- | --- | --- | --- |
{rows}

![the ball over the rally](rally_top_view.png)

![modules of both robots](rally_timeline.png)
"""
    path = run_dir / "report.md"
    path.write_text(md)
    return path
