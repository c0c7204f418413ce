"""Upper bounds for stage 4's mover guard: its rule fed the truth in one respect.

Not a result of the robot's: the sim's ground truth reaches the brain here, and only here.
``--knows always``: the guard's rule (:func:`services.qlearner.movers.guarded`) gets the
shuttle's true position and velocity in place of the robot's own tracks of it at every
decision; ``--knows in-view`` only while the shuttle shows in the camera, or in the same
camera with a pinhole lens ``--view-deg`` wide (a view the robot does not have), carried on
at its last velocity out of view for the guard's ``keep_s``, as the tracks are; the standing
box stays the robot's own track. ``--knows own --odometry true`` keeps the robot's
own tracks but carries them by its true motion from the sim, not by the motion stage 1's
flows give each action. Why: it splits what is left of the coordination goal between what
the robot sees of the mover, how it follows it, and what its rule does with it. It replays
the evaluation's unseen coordination starts on a finished run's stored models, in process,
like ``sketch_rerun.py``, and prints one JSON object last::

    .venv/bin/python benchmarks/sketch_oracle.py runs/seeds-s9/s0 --seed 0 --knows always
    .venv/bin/python benchmarks/sketch_oracle.py runs/seeds-s9/s0 --seed 0 --knows in-view \
        --view-deg 120
    .venv/bin/python benchmarks/sketch_oracle.py runs/seeds-s9/s0 --seed 0 --knows own \
        --odometry true
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
from pathlib import Path

import numpy as np

from orchestrator.sketch.experiment import Experimenter
from orchestrator.sketch.phases import Budget, evaluate, evaluation_summary
from orchestrator.sketch.run import ROBOT, copied_models, local_experimenter, quiet
from orchestrator.sketch.sight import Sight
from services.perception.geometry import Rigid
from services.qlearner.movers import MoverGuard
from sim.core import SimCore
from sim.lens import Lens

MOVER = "shuttle"


def eye_pose(core: SimCore) -> tuple[np.ndarray, float]:
    """The point on the floor under the robot's lens and the camera's heading (its floor
    frame's origin and axis), from the sim."""
    eye, axes = core.robots[ROBOT].body.camera_pose()
    return np.asarray(eye[:2]), math.atan2(axes[1, 0], axes[0, 0])


def to_floor_frame(yaw: float) -> np.ndarray:
    """The world's xy into a floor frame heading ``yaw`` (ahead, left)."""
    return np.array([[math.cos(yaw), math.sin(yaw)], [-math.sin(yaw), math.cos(yaw)]])


class Truth:
    """The shuttle's motion in the robot's floor frame (ahead, left of the point under its
    lens), from the sim; with ``sight`` what was last seen through it instead, carried on."""

    def __init__(self, core: SimCore, sight: Sight | None) -> None:
        self.core, self.sight = core, sight
        self.last: tuple[float, np.ndarray, np.ndarray] | None = None

    def movers(self, t_s: float, keep_s: float) -> list[tuple[np.ndarray, np.ndarray]]:
        eye, yaw = eye_pose(self.core)
        shuttle = self.core.world.obstacles[MOVER]
        xy = shuttle.xy_at(shuttle.elapsed_s)
        velocity = (shuttle.xy_at(shuttle.elapsed_s + 0.05) - xy) / 0.05
        poses = {p.name: p for p in self.core.referee.poses()}
        if self.sight is None or self.sight.in_view(poses[ROBOT], poses[MOVER]):
            self.last = (t_s, xy, velocity)
        if self.last is None or t_s - self.last[0] > keep_s:
            return []
        seen_s, seen_xy, seen_velocity = self.last
        at = seen_xy + seen_velocity * (t_s - seen_s)
        to_robot = to_floor_frame(yaw)
        return [(to_robot @ (at - eye), to_robot @ seen_velocity)]


class TruthGuard(MoverGuard):
    """The guard with :class:`Truth` for its movers when ``truth`` is set, and carried by the
    robot's true motion when ``core`` is set (both set before episodes run); else the
    guard itself."""

    truth: Truth | None = None
    core: SimCore | None = None
    pose: tuple[np.ndarray, float] | None = None
    """Where the lens was at the last decision (this guard's own, from ``core``)."""

    def reset(self) -> None:
        super().reset()
        self.pose = None
        if TruthGuard.truth is not None:
            TruthGuard.truth.last = None

    def motion(self, last: int, frames: float) -> Rigid:
        if TruthGuard.core is None:
            return super().motion(last, frames)
        before, self.pose = self.pose, eye_pose(TruthGuard.core)
        if before is None:
            return super().motion(last, frames)
        shift = to_floor_frame(before[1]) @ (self.pose[0] - before[0])
        turn = math.remainder(self.pose[1] - before[1], math.tau)
        return Rigid(turn, (float(shift[0]), float(shift[1])))

    def movers(self, t_s: float) -> list[tuple[np.ndarray, np.ndarray]]:
        if TruthGuard.truth is None:
            return super().movers(t_s)
        return TruthGuard.truth.movers(t_s, self.config.keep_s)


def sight_of(experimenter: Experimenter, view_deg: float | None) -> Sight:
    """The robot's sight, or the same camera's with a pinhole lens ``view_deg`` wide (the
    image as many pixels across)."""
    if view_deg is None:
        return experimenter.sight
    lens = experimenter.sight.lens
    return dataclasses.replace(
        experimenter.sight, lens=Lens("pinhole", view_deg, lens.width_px, lens.height_px)
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("run_dir", type=Path, help="a run folder with models/ in it")
    parser.add_argument("--seed", type=int, required=True, help="the run's seed")
    parser.add_argument("--episodes", type=int, default=20)
    parser.add_argument("--knows", choices=("always", "in-view", "own"), default="always")
    parser.add_argument(
        "--view-deg", type=float, help="with --knows in-view: a pinhole this wide, not the robot's"
    )
    parser.add_argument(
        "--odometry", choices=("own", "true"), default="own", help="what carries the tracks"
    )
    args = parser.parse_args()
    if args.view_deg is not None and not (args.knows == "in-view" and 0 < args.view_deg < 170):
        parser.error("--view-deg goes with --knows in-view, between 0 and 170")
    try:
        with (
            copied_models(args.run_dir) as work,
            local_experimenter(work, args.seed, guard_type=TruthGuard) as (ex, local),
        ):
            if args.knows != "own":
                sight = sight_of(ex, args.view_deg) if args.knows == "in-view" else None
                TruthGuard.truth = Truth(local.core, sight)
            if args.odometry == "true":
                TruthGuard.core = local.core
            budget = Budget(eval_episodes=args.episodes)
            evaluation = evaluate(ex, args.seed, budget, quiet, ("coordination",))
    except FileNotFoundError as exc:
        parser.error(str(exc))
    coordination = evaluation_summary(evaluation)["coordination"]
    print(
        json.dumps(
            {
                "run": str(args.run_dir),
                "seed": args.seed,
                "knows": args.knows,
                "view_deg": args.view_deg,
                "odometry": args.odometry,
                "coordination": coordination,
            }
        )
    )


if __name__ == "__main__":
    main()
