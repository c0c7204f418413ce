"""What a humanoid's kick does to the ball, measured with the sim's ground truth.

For each humanoid and a grid over the kick primitive's parameters, the ball is put at the
kicking position in front of the kicking foot (the approach experiment's spot, 0.13 m ahead of
the root on the foot's line) with a random offset of up to ±2 cm along each axis; the kick runs
with the CoP feedback on, the body stands on for a second (a fall counts until then), and the
ball rolls on alone until it stops. Per kick: travel, speed as it passes 1.0 m and 1.5 m from
its start, heading, peak height, falls and the support foot's CoP trace (y_CoP − y0_CoP in
single support). A free roll measures the ball's rolling resistance. Kicks alternate feet; a
right kick is given the mirrored hip yaw and reported in the left foot's terms. Prints one JSON
object last::

    .venv/bin/python benchmarks/kick_physics.py --trials 4 --brief
    .venv/bin/python benchmarks/kick_physics.py --robots hoap1 --levels 3 --trials 10
    .venv/bin/python benchmarks/kick_physics.py --trials 1 --brief --cop-figure kick_cop.png
"""

from __future__ import annotations

import argparse
import itertools
import json
import math
import time
from typing import Any

import numpy as np
import pybullet as pb

from orchestrator.approach.experiment import KICK_SPOT_X_M
from sim import spec as spec_mod
from sim.conformance import Bench
from sim.core import CONTROL_DT_S, PHYSICS_DT_S

OFFSET_M = 0.02
"""Largest random offset of the ball from the kicking position, along each axis."""
MARKS_M = (1.0, 1.5)
"""Distances from its start at which the ball's speed is recorded (a partner's range)."""
ARRIVAL_M_S = (0.3, 1.0)
"""Speeds at a partner that a trap can stop."""
STAND_AFTER_S = 1.0
ROLL_LIMIT_S = 20.0
STOPPED_M_S = 0.01


def ball_state(bench: Bench) -> tuple[np.ndarray, np.ndarray]:
    """The ball's ground-truth position and linear velocity."""
    assert bench.world.ball_id is not None
    ball, client = bench.world.ball_id, bench.client
    position, _ = pb.getBasePositionAndOrientation(ball, physicsClientId=client)
    velocity, _ = pb.getBaseVelocity(ball, physicsClientId=client)
    return np.array(position), np.array(velocity)


def kick_once(
    bench: Bench, side: str, params: dict[str, float], offset_m: tuple[float, float]
) -> dict[str, Any]:
    """One kick from the stance at the origin; the bench is spent afterwards (body removed)."""
    body, firmware = bench.body, bench.firmware
    kicker, support = (0, 1) if side == "left" else (1, 0)
    foot = body.spec.feet[kicker]
    foot_y_m = float(body.link_frame(body.link_index[foot.link])[0][1])
    foot_y_m += body.spec.link(foot.link).xyz_m[1]  # the sole's centre line
    start = np.array([KICK_SPOT_X_M + offset_m[0], foot_y_m + offset_m[1]])
    bench.world.place_ball((float(start[0]), float(start[1])), 0.0, 0.0)
    centre_y_m = float(np.mean([p[1] for p in body.spec.feet[support].sensors_xy_m]))
    cop_dev: list[float] = []
    track: list[tuple[float, float, float, float]] = []  # t, distance, speed, height
    max_tilt, fell, t = 0.0, False, 0.0

    def record() -> None:
        position, velocity = ball_state(bench)
        distance = float(np.hypot(*(position[:2] - start)))
        track.append((t, distance, float(np.hypot(*velocity[:2])), float(position[2])))

    firmware.start(f"kick_{side}", params)
    done, kick_s = False, math.inf
    while t < kick_s + STAND_AFTER_S:
        if not done and firmware.tick(CONTROL_DT_S):
            done, kick_s = True, t
        bench.step()
        t += CONTROL_DT_S
        record()
        max_tilt = max(max_tilt, body.tilt_rad())
        fell = fell or firmware.fallen()
        forces, cops = body.foot_sensors()
        if not done and forces[kicker].sum() == 0.0 and forces[support].sum() > 0.0:
            cop_dev.append(float(cops[support, 1]) - centre_y_m)
    pb.removeBody(body.id, physicsClientId=bench.client)  # the ball rolls on alone, faster
    while t < kick_s + ROLL_LIMIT_S and track[-1][2] > STOPPED_M_S:
        bench.step()
        t += CONTROL_DT_S
        record()
    rows = np.array(track)
    position, _ = ball_state(bench)
    dx, dy = position[:2] - start
    out: dict[str, Any] = {
        "side": side,
        "params": {k: round(v, 4) for k, v in params.items()},
        "offset_m": [round(o, 4) for o in offset_m],
        "fell": fell,
        "max_tilt_rad": round(max_tilt, 3),
        "distance_m": round(float(rows[-1, 1]), 3),
        "heading_rad": round(math.atan2(dy, dx), 3),
        "peak_speed_m_s": round(float(rows[:, 2].max()), 3),
        "max_height_m": round(float(rows[:, 3].max()), 3),
        "kick_s": round(kick_s, 3),
        "cop_y_rms_m": round(float(np.sqrt(np.mean(np.square(cop_dev)))), 4) if cop_dev else None,
        "cop_y_max_m": round(float(np.abs(cop_dev).max()), 4) if cop_dev else None,
    }
    for mark in MARKS_M:
        past = np.nonzero(rows[:, 1] >= mark)[0]
        speed = round(float(rows[past[0], 2]), 3) if len(past) else None
        out[f"speed_at_{mark:.1f}_m_s"] = speed
    return out


def cop_trace(name: str, feedback: bool, side: str = "left") -> tuple[np.ndarray, bool]:
    """The support foot's y_CoP − y0_CoP through one straight middle-speed kick (single support
    only, NaN elsewhere), with the CoP feedback on or off; and whether the body fell."""
    spec = spec_mod.load(name)
    bench = Bench(spec, ball=True)
    try:
        firmware, body = bench.firmware, bench.body
        if not feedback:
            firmware.cop_gain_rad_per_m_s = 0.0  # type: ignore[attr-defined]
        kick = next(p for p in firmware.primitives() if p.name == f"kick_{side}")
        params = {p.name: 0.0 if p.name == "hip_yaw" else (p.min + p.max) / 2 for p in kick.params}
        kicker, support = (0, 1) if side == "left" else (1, 0)
        centre_y_m = float(np.mean([p[1] for p in body.spec.feet[support].sensors_xy_m]))
        firmware.start(f"kick_{side}", params)
        rows, fell, done = [], False, False
        while not done:
            done = firmware.tick(CONTROL_DT_S)
            bench.step()
            forces, cops = body.foot_sensors()
            single = forces[kicker].sum() == 0.0 and forces[support].sum() > 0.0
            rows.append(float(cops[support, 1]) - centre_y_m if single else math.nan)
            fell = fell or firmware.fallen()
        return np.array(rows), fell
    finally:
        bench.close()


def cop_figure(robots: list[str], path: str) -> dict[str, Any]:
    """Fig. 9c: the support foot's CoP through a kick with and without the feedback."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(robots), figsize=(4.5 * len(robots), 3.2), squeeze=False)
    out: dict[str, Any] = {}
    for ax, name in zip(axes[0], robots, strict=True):
        for feedback, style in ((True, "-"), (False, "--")):
            trace, fell = cop_trace(name, feedback)
            t = np.arange(len(trace)) * CONTROL_DT_S
            label = f"feedback {'on' if feedback else 'off'}{' (fell)' if fell else ''}"
            ax.plot(t, 1000 * trace, style, label=label)
            rms = float(np.sqrt(np.nanmean(np.square(trace))))
            out[f"{name}_{'on' if feedback else 'off'}"] = {
                "cop_y_rms_m": round(rms, 4),
                "fell": fell,
            }
        ax.set_title(f"{name}: support-foot CoP during a kick", fontsize=9)
        ax.set_xlabel("time [s]")
        ax.set_ylabel("y_CoP − y0_CoP [mm]")
        ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return out


def free_roll(speed_m_s: float = 1.0) -> dict[str, float]:
    """Roll the ball alone at ``speed_m_s``: its deceleration and how far it goes."""
    bench = Bench(spec_mod.load("hoap1"), ball=True)
    try:
        pb.removeBody(bench.body.id, physicsClientId=bench.client)
        bench.world.place_ball((0.0, 0.0), speed_m_s, 0.0)
        speeds = [speed_m_s]
        while speeds[-1] > STOPPED_M_S:
            pb.stepSimulation(physicsClientId=bench.client)
            speeds.append(float(np.hypot(*ball_state(bench)[1][:2])))
        position, _ = ball_state(bench)
        decel = (speeds[0] - speeds[int(1.0 / PHYSICS_DT_S)]) / 1.0
        return {
            "start_speed_m_s": speed_m_s,
            "decel_m_s2": round(decel, 4),
            "v2_loss_per_m_m2_s2": round(2.0 * decel, 4),
            "travel_m": round(float(np.hypot(*position[:2])), 3),
            "roll_s": round(len(speeds) * PHYSICS_DT_S, 2),
        }
    finally:
        bench.close()


def _stats(rows: list[dict[str, Any]], name: str) -> list[float] | None:
    values = [r[name] for r in rows if r[name] is not None]
    if not values:
        return None
    return [round(float(np.mean(values)), 3), min(values), max(values)]


def _arrives(row: dict[str, Any], mark: float) -> bool:
    speed = row[f"speed_at_{mark:.1f}_m_s"]
    return speed is not None and ARRIVAL_M_S[0] <= speed <= ARRIVAL_M_S[1]


def summarise(kicks: list[dict[str, Any]]) -> dict[str, Any]:
    """Per parameter setting: [mean, min, max] of travel, speeds and heading; falls; passes."""
    groups: dict[str, list[dict[str, Any]]] = {}
    for kick in kicks:
        groups.setdefault(json.dumps(kick["params"], sort_keys=True), []).append(kick)
    table = []
    for key, rows in groups.items():
        params = json.loads(key)
        entry: dict[str, Any] = {"params": params, "kicks": len(rows)}
        entry["falls"] = sum(r["fell"] for r in rows)
        for name in ("distance_m", "speed_at_1.0_m_s", "speed_at_1.5_m_s", "heading_rad"):
            entry[name] = _stats(rows, name)
        entry["heading_error_max_rad"] = round(
            max(abs(r["heading_rad"] - params.get("hip_yaw", 0.0)) for r in rows), 3
        )
        for mark in MARKS_M:
            entry[f"passes_{mark:.1f}_m"] = sum(_arrives(r, mark) for r in rows)
        entry["cop_y_rms_m"] = _stats(rows, "cop_y_rms_m")
        table.append(entry)
    summary: dict[str, Any] = {"kicks": len(kicks), "falls": sum(k["fell"] for k in kicks)}
    for mark in MARKS_M:
        summary[f"passes_{mark:.1f}_m"] = sum(_arrives(k, mark) for k in kicks)
    return {**summary, "by_params": table}


def run(robots: list[str], levels: int, trials: int, seed: int) -> dict[str, Any]:
    """Kick ``trials`` times per grid point per robot (alternating feet) and summarise."""
    rng = np.random.default_rng(seed)
    result: dict[str, Any] = {"ball_free_roll": free_roll(1.0), "robots": {}}
    for name in robots:
        spec = spec_mod.load(name)
        probe = Bench(spec)
        try:
            kick = next(p for p in probe.firmware.primitives() if p.name == "kick_left")
        finally:
            probe.close()
        grids = [np.linspace(p.min, p.max, levels) for p in kick.params]
        kicks = []
        began = time.perf_counter()
        for values in itertools.product(*grids):
            params = {p.name: float(v) for p, v in zip(kick.params, values, strict=True)}
            for trial in range(trials):
                side = ("left", "right")[trial % 2]
                sent = dict(params)
                if side == "right" and "hip_yaw" in sent:
                    sent["hip_yaw"] = -sent["hip_yaw"]
                dx, dy = rng.uniform(-OFFSET_M, OFFSET_M, 2)
                bench = Bench(spec, ball=True, seed=seed)
                try:
                    row = kick_once(bench, side, sent, (float(dx), float(dy)))
                finally:
                    bench.close()
                if side == "right":
                    row["heading_rad"] = -row["heading_rad"]
                    row["params"] = {k: round(v, 4) for k, v in params.items()}
                kicks.append(row)
        result["robots"][name] = {
            "params": [p.model_dump() for p in kick.params],
            "wall_s": round(time.perf_counter() - began, 1),
            **summarise(kicks),
            "kicks_raw": kicks,
        }
    return result


def main() -> None:
    """Parse the arguments, run, print the JSON result."""
    parser = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    parser.add_argument("--robots", nargs="+", default=["hoap1", "hoap2"])
    parser.add_argument("--levels", type=int, default=3, help="grid points per kick parameter")
    parser.add_argument("--trials", type=int, default=4, help="kicks per grid point")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--brief", action="store_true", help="leave out the per-kick rows")
    parser.add_argument("--cop-figure", help="also draw the CoP with and without feedback here")
    args = parser.parse_args()
    result = run(args.robots, args.levels, args.trials, args.seed)
    if args.cop_figure:
        result["cop"] = cop_figure(args.robots, args.cop_figure)
    if args.brief:
        for robot in result["robots"].values():
            robot.pop("kicks_raw")
    print(json.dumps(result))


if __name__ == "__main__":
    main()
