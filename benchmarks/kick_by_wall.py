"""Whether a humanoid stays up kicking with its back near the field's wall.

The pass field is walled (``sim/worlds/pass.toml``: 4 × 3 m), and a rally whose pair walks
across the field brings a robot's back to the wall. Here the body stands with its back
``gap`` metres from a wall of the bench's field (root to the wall's face, turned by
``--yaw``), the ball at the kicking spot in front of the kicking foot, and kicks; a fall
counts until a second and a half after the kick. Prints one JSON object last::

    .venv/bin/python benchmarks/kick_by_wall.py
    .venv/bin/python benchmarks/kick_by_wall.py --robot hoap2 --swing 0.9
"""

from __future__ import annotations

import argparse
import json
import math

import numpy as np

from orchestrator.approach.experiment import KICK_SPOT_X_M
from sim import spec as spec_mod
from sim.conformance import Bench
from sim.core import CONTROL_DT_S

GAPS_M = (0.06, 0.07, 0.073, 0.075, 0.09, 0.2, 1.0)
STAND_AFTER_S = 1.5


def kick_fell(robot: str, gap_m: float, yaw_rad: float, params: dict[str, float]) -> bool:
    """One left kick with the root ``gap_m`` in front of the wall at x = −20 m."""
    bench = Bench(spec_mod.load(robot), ball=True)
    try:
        half = bench.world.spec.field.size_m[0] / 2.0
        bench.body.place((-half + gap_m, 0.0), yaw_rad)
        xy, yaw = bench.planar_pose()
        c, s = math.cos(yaw), math.sin(yaw)
        foot = bench.body.spec.feet[0]
        at = np.array(bench.body.link_frame(bench.body.link_index[foot.link])[0][:2]) - xy
        left_m = -s * at[0] + c * at[1] + bench.body.spec.link(foot.link).xyz_m[1]
        ahead = (KICK_SPOT_X_M, left_m)
        ball = (xy[0] + c * ahead[0] - s * ahead[1], xy[1] + s * ahead[0] + c * ahead[1])
        bench.world.place_ball((float(ball[0]), float(ball[1])), 0.0, 0.0)
        fell = bench.run("kick_left", params).fell
        t = 0.0
        while t < STAND_AFTER_S and not fell:
            bench.step()
            t += CONTROL_DT_S
            fell = bench.firmware.fallen()
        return fell
    finally:
        bench.close()


def main() -> None:
    """Parse the arguments, kick at each gap, print the JSON result."""
    parser = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    parser.add_argument("--robot", default="hoap1")
    parser.add_argument("--yaw", type=float, default=-0.388, help="heading, rad (0: +x)")
    parser.add_argument("--hip-yaw", type=float, default=-0.048)
    parser.add_argument("--swing", type=float, default=0.813)
    args = parser.parse_args()
    params = {"hip_yaw": args.hip_yaw, "swing": args.swing}
    falls = {f"{gap:.3f}": kick_fell(args.robot, gap, args.yaw, params) for gap in GAPS_M}
    print(json.dumps({"robot": args.robot, "yaw_rad": args.yaw, "params": params, "fell": falls}))


if __name__ == "__main__":
    main()
