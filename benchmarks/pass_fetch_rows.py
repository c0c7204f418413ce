"""Where a ball at rest appears in each humanoid's own camera, by its distance ahead, beside the
partner's knees: the measure behind the pass's fetch rule (``BehaviorConfig.mine_share``).

On the pass layout each robot faces its partner 1 m away; the ball is placed on the line
between them at each distance and the robot's camera frame goes through the vision's colour
classes. ``share`` is the ball's row as a share of the rows from the partner's knees down to
the image's bottom; the midpoint (0.5 m) is where a fetch rule must tip over.

Run: ``python benchmarks/pass_fetch_rows.py``; one JSON object last.
"""

from __future__ import annotations

import json

import cv2

from schemas.commands import SimFixture
from services.perception.cues import PARTNER_LABELS
from services.vision.colour import DEFAULT_COLOURS, detect_blobs
from sim.core import SimCore
from sim.world import load_world

DISTANCES_M = (0.15, 0.25, 0.35, 0.45, 0.5, 0.55, 0.65, 0.8, 0.95)


def main() -> None:
    layout = load_world("pass")
    core = SimCore(layout, seed=0)
    rows: dict[str, list[dict[str, float]]] = {}
    try:
        for placed in layout.robots:
            toward = 1.0 if placed.xy_m[0] < 0 else -1.0
            rows[placed.name] = []
            for i, d in enumerate(DISTANCES_M):
                x = placed.xy_m[0] + toward * d
                core.fixture(SimFixture(seq=i + 1, action="place_ball", x_m=x, y_m=0.0))
                image = core.robots[placed.name].body.camera_image()
                blobs = detect_blobs(cv2.cvtColor(image, cv2.COLOR_RGB2HSV), DEFAULT_COLOURS)
                height = image.shape[0]
                ball = [b.center_px[1] for b in blobs if b.label == "ball"]
                knees = [b.center_px[1] for b in blobs if b.label in PARTNER_LABELS]
                if not ball or not knees:
                    continue
                knee = min(knees)
                share = (ball[0] - knee) / (height - knee)
                rows[placed.name].append(
                    {
                        "ball_ahead_m": d,
                        "ball_row_px": ball[0],
                        "knee_row_px": knee,
                        "share": round(share, 3),
                    }
                )
    finally:
        core.close()
    at_midpoint = {
        robot: next(r["share"] for r in found if r["ball_ahead_m"] == 0.5)
        for robot, found in rows.items()
    }
    print(json.dumps({"rows": rows, "share_at_midpoint": at_midpoint}))


if __name__ == "__main__":
    main()
