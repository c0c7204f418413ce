"""An upper bound for stage 4's mover guard: its rule fed the shuttle's true motion.

Not a result of the robot's: the sim's ground truth reaches the brain here, and only here.
The guard's rule (:func:`services.qlearner.movers.guarded`) gets the shuttle's true position
and velocity in place of the robot's own tracks of it, ``--knows always`` at every decision,
or ``--knows in-view`` only while the shuttle shows in the camera (carried on at its last
velocity out of view for the guard's ``keep_s``, as the tracks are); the standing box stays
the robot's own track. Why: it splits what is left of the coordination goal between what
the robot sees of the mover and what its rule does with it. It replays the evaluation's
unseen coordination starts on a finished run's stored models, in process, like
``sketch_rerun.py``, and prints one JSON object last::

    .venv/bin/python benchmarks/sketch_oracle.py runs/seeds-s9/s0 --seed 0 --knows always
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

import numpy as np

import services.qlearner.agent as agent_module
from orchestrator.sketch.experiment import Experimenter
from orchestrator.sketch.phases import Budget, evaluate, evaluation_summary
from orchestrator.sketch.run import ROBOT, copied_models, local_experimenter, quiet
from schemas.cues import VisionCues
from services.qlearner.movers import MoverGuard, guarded
from sim.core import SimCore

MOVER = "shuttle"


class Truth:
    """The shuttle's motion in the robot's floor frame (ahead, left of the point under its
    lens), from the sim; ``in_view_only`` keeps what was last seen instead, carried on."""

    def __init__(self, core: SimCore, experimenter: Experimenter, in_view_only: bool) -> None:
        self.core, self.experimenter, self.in_view_only = core, experimenter, in_view_only
        self.last: tuple[float, np.ndarray, np.ndarray] | None = None

    def movers(self, t_s: float, keep_s: float) -> list[tuple[np.ndarray, np.ndarray]]:
        robot = self.core.robots[ROBOT]
        eye, axes = robot.body.camera_pose()
        yaw = math.atan2(axes[1, 0], axes[0, 0])
        to_robot = np.array([[math.cos(yaw), math.sin(yaw)], [-math.sin(yaw), math.cos(yaw)]])
        shuttle = self.core.world.obstacles[MOVER]
        xy = shuttle.xy_at(shuttle.elapsed_s)
        velocity = (shuttle.xy_at(shuttle.elapsed_s + 0.05) - xy) / 0.05
        poses = {p.name: p for p in self.core.referee.poses()}
        if not self.in_view_only or self.experimenter.sight.in_view(poses[ROBOT], poses[MOVER]):
            self.last = (t_s, xy, velocity)
        if self.last is None or t_s - self.last[0] > keep_s:
            return []
        seen_s, seen_xy, seen_velocity = self.last
        at = seen_xy + seen_velocity * (t_s - seen_s)
        return [(to_robot @ (at - eye[:2]), to_robot @ seen_velocity)]


class TruthGuard(MoverGuard):
    """The guard with :class:`Truth` for its movers (``truth`` is set before episodes run)."""

    truth: Truth | None = None

    def reset(self) -> None:
        super().reset()
        if TruthGuard.truth is not None:
            TruthGuard.truth.last = None

    def decide(self, intended: int, last: int, frames: float, cues: VisionCues | None) -> int:
        self.tracks.moved(self.motions[last].scaled(frames))
        if cues is None or TruthGuard.truth is None:
            return intended
        self.tracks.saw(cues.blobs, cues.stamp_s)
        config = self.tracks.config
        movers = TruthGuard.truth.movers(cues.stamp_s, config.keep_s)
        statics = self.tracks.statics(cues.stamp_s)
        return guarded(intended, self.paths, self.rates, movers, config, statics)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("run_dir", type=Path, help="a run folder with models/ in it")
    parser.add_argument("--seed", type=int, required=True, help="the run's seed")
    parser.add_argument("--episodes", type=int, default=20)
    parser.add_argument("--knows", choices=("always", "in-view"), default="always")
    args = parser.parse_args()
    agent_module.MoverGuard = TruthGuard  # type: ignore[misc]  # the agent builds this guard
    try:
        with copied_models(args.run_dir) as work, local_experimenter(work, args.seed) as runs:
            ex, local = runs
            TruthGuard.truth = Truth(local.core, ex, args.knows == "in-view")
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
                "coordination": coordination,
            }
        )
    )


if __name__ == "__main__":
    main()
