"""How straight the rally's kicks went by where the approach left the ball (a kick gate's case).

The approach arrives with the ball within ``arrive_ball_px`` of its kicking position; the kick
net learned from balls within a pixel or two of it. For each pass of the given rally folders
(``run pass`` run dirs), the ball's offset from the kicking position at the approach's arrival
(its logged ``s_ball``) is paired with the referee's verdict on the kick that followed; per
band of the larger offset across or along, the kicks' heading errors and failed passes.
Prints one JSON object last::

    .venv/bin/python benchmarks/kick_offsets.py runs/pass-*-s0 runs/pass-*-s1
"""

from __future__ import annotations

import argparse
import json
import re
from pathlib import Path
from typing import Any

import numpy as np

BANDS_PX = ((0.0, 1.0), (1.0, 2.0), (2.0, 3.0), (3.0, 5.0))
"""Bands of the ball's offset from the kicking position, in pixels."""
S_BALL = re.compile(r"s_ball \[([-\d.]+), ([-\d.]+)\]")


def kicks_of(run: Path) -> list[tuple[float, float, float, bool]]:
    """(offset across, offset along, |heading error|, pass) for each judged kick of a rally."""
    passes = json.loads((run / "report.json").read_text())["passes"]
    judged = {round(p["kicked_s"], 1): p for p in passes}
    arrived: dict[str, tuple[float, float]] = {}
    rows = []
    for line in (run / "decisions.jsonl").read_text().splitlines():
        decision = json.loads(line)
        found = S_BALL.search(decision["reason"])
        if decision["reason"].startswith("arrived") and found:
            arrived[decision["robot"]] = (float(found[1]), float(found[2]))
        elif decision["module"] == "kick_partner" and decision["reason"] == "kick":
            verdict = judged.get(round(decision["t_s"], 1))
            offset = arrived.pop(decision["robot"], None)
            if verdict is None or offset is None or not (verdict["success"] or verdict["why"]):
                continue  # no arrival before it, or the rally ended before its verdict
            rows.append((*offset, abs(verdict["heading_error_rad"] or 0.0), verdict["success"]))
    return rows


def summary(rows: list[tuple[float, float, float, bool]]) -> list[dict[str, Any]]:
    """Per band of the larger offset: kicks, median and 90th percentile heading error, fails."""
    table = np.array(rows, dtype=np.float64).reshape(-1, 4)
    offset = np.abs(table[:, :2]).max(axis=1)
    out = []
    for low, high in BANDS_PX:
        band = table[(offset >= low) & (offset < high)]
        if len(band):
            out.append(
                {
                    "offset_px": [low, high],
                    "kicks": len(band),
                    "heading_error_rad_median": round(float(np.median(band[:, 2])), 3),
                    "heading_error_rad_p90": round(float(np.percentile(band[:, 2], 90)), 3),
                    "failed_passes": int((band[:, 3] == 0).sum()),
                }
            )
    return out


def main() -> None:
    """Parse the rally folders, print the JSON result."""
    parser = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    parser.add_argument("runs", nargs="+", type=Path, help="run pass folders")
    args = parser.parse_args()
    rows = [row for run in args.runs for row in kicks_of(run)]
    print(json.dumps({"rallies": len(args.runs), "kicks": len(rows), "bands": summary(rows)}))


if __name__ == "__main__":
    main()
