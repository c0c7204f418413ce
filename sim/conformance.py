"""A conformance check of humanoid firmware, run over every humanoid spec (like ``check_env``).

For one spec it checks what a learner relies on: each approach primitive moves the body the
way its name says (sign of the displacement and of the turn), grows with each parameter, never
falls, and repeats exactly for the same commands; out-of-range and NaN parameters are refused.
A new body is tested by adding its spec file; ``python -m sim.conformance`` checks them all.
"""

from __future__ import annotations

import math
import sys
from dataclasses import dataclass

import numpy as np
import pybullet as pb

from schemas.commands import PrimitiveSpec
from sim import firmware as firmware_registry
from sim import spec as spec_mod
from sim.body import Body
from sim.core import CONTROL_DT_S, CONTROL_HZ, PHYSICS_DT_S, PHYSICS_HZ, SOLVER_ITERATIONS
from sim.firmware.base import Firmware
from sim.world import BallSpec, FieldSpec, World, WorldSpec

EFFECT_OF_PARAM = {
    "stride": "forward_m",
    "back": "back_m",
    "drift": "left_m",
    "side": "left_m",
    "turn": "turn_rad",
}
"""What each walking parameter moves; lateral and turning effects point to the named side."""
MIN_EFFECT = {"forward_m": 0.004, "back_m": 0.004, "left_m": 0.002, "turn_rad": 0.03}
"""Smallest change across a parameter's range that counts as 'grows with it'."""
APPROACH_PRIMITIVES = 8
"""Forward, back, curve and side steps, each led by either foot."""


@dataclass(frozen=True)
class Outcome:
    """What one primitive did, in the body's frame at its start."""

    forward_m: float
    left_m: float
    turn_rad: float
    max_tilt_rad: float
    fell: bool


class Bench:
    """One body alone on a large floor, stepped as the sim steps it (240 Hz physics, 120 Hz
    control, the sim's solver iterations), with an optional ball."""

    def __init__(self, spec: spec_mod.RobotSpec, ball: bool = False, seed: int = 0) -> None:
        self.client = pb.connect(pb.DIRECT)
        c = self.client
        pb.setGravity(0.0, 0.0, -9.81, physicsClientId=c)
        pb.setPhysicsEngineParameter(
            fixedTimeStep=PHYSICS_DT_S,
            numSolverIterations=SOLVER_ITERATIONS,
            deterministicOverlappingPairs=1,
            physicsClientId=c,
        )
        layout = WorldSpec(
            name="bench",
            field=FieldSpec(size_m=(40.0, 40.0), texture_px=16),
            ball=BallSpec(xy_m=(10.0, 10.0)) if ball else None,
        )
        self.world = World(c, layout, seed)
        self.body = Body(c, spec, PHYSICS_DT_S)
        self.firmware: Firmware = firmware_registry.make(self.body, spec)
        self.body.place((0.0, 0.0), 0.0)
        self.sim_time_s = 0.0

    def close(self) -> None:
        """Disconnect the physics client."""
        pb.disconnect(physicsClientId=self.client)

    def step(self) -> None:
        """Physics for one control period."""
        for _ in range(PHYSICS_HZ // CONTROL_HZ):
            pb.stepSimulation(physicsClientId=self.client)
        self.sim_time_s += CONTROL_DT_S

    def run(self, primitive: str, params: dict[str, float]) -> Outcome:
        """Run one primitive to its end (or a fall) and say how the body moved."""
        start_xy, start_yaw = self.planar_pose()
        self.firmware.start(primitive, params)
        max_tilt = 0.0
        while True:
            done = self.firmware.tick(CONTROL_DT_S)
            self.step()
            max_tilt = max(max_tilt, self.body.tilt_rad())
            if self.firmware.fallen():
                self.firmware.stop()
                done = True
            if done:
                break
        xy, yaw = self.planar_pose()
        c, s = math.cos(start_yaw), math.sin(start_yaw)
        d = xy - start_xy
        return Outcome(
            forward_m=float(c * d[0] + s * d[1]),
            left_m=float(-s * d[0] + c * d[1]),
            turn_rad=math.remainder(yaw - start_yaw, math.tau),
            max_tilt_rad=max_tilt,
            fell=self.firmware.fallen(),
        )

    def planar_pose(self) -> tuple[np.ndarray, float]:
        """The root's ground-truth position over the floor and its heading."""
        position, _ = self.body.base_pose()
        return position[:2].copy(), self.body.yaw_rad()


def _side(primitive: PrimitiveSpec) -> float:
    return 1.0 if primitive.name.endswith("_left") else -1.0


def _signed(outcome: Outcome, effect: str, side: float) -> float:
    if effect == "back_m":
        return -outcome.forward_m
    value = getattr(outcome, effect)
    return value if effect == "forward_m" else side * value


def check_spec(spec: spec_mod.RobotSpec, levels: tuple[float, ...] = (0.2, 0.6, 1.0)) -> list[str]:
    """Every way this humanoid fails the contract (empty when it conforms)."""
    problems: list[str] = []
    bench = Bench(spec)
    try:
        approach = [p for p in bench.firmware.primitives() if p.module == "approach"]
        if len(approach) != APPROACH_PRIMITIVES:
            problems.append(
                f"{spec.name}: {len(approach)} approach primitives, expected {APPROACH_PRIMITIVES}"
            )
        for primitive in bench.firmware.primitives():
            problems += _check_refusals(spec.name, primitive)
        for primitive in approach:
            problems += _check_walk(spec.name, bench, primitive, levels)
    finally:
        bench.close()
    problems += _check_determinism(spec, approach)
    return problems


def _check_refusals(name: str, primitive: PrimitiveSpec) -> list[str]:
    problems = []
    for param in primitive.params:
        middle = {p.name: 0.5 * (p.min + p.max) for p in primitive.params}
        if not param.meaning or not param.unit:
            problems.append(f"{name}.{primitive.name}.{param.name}: no meaning or unit")
        for bad in (math.nan, param.max + 1.0, param.min - 1.0):
            if primitive.refuse({**middle, param.name: bad}) is None:
                problems.append(f"{name}.{primitive.name}: {param.name}={bad} was not refused")
    return problems


def _check_walk(
    name: str, bench: Bench, primitive: PrimitiveSpec, levels: tuple[float, ...]
) -> list[str]:
    problems = []
    side = _side(primitive)
    for param in primitive.params:
        effect = EFFECT_OF_PARAM.get(param.name)
        if effect is None:
            problems.append(f"{name}.{primitive.name}: no known effect for {param.name}")
            continue
        others = {p.name: 0.5 * (p.min + p.max) for p in primitive.params if p is not param}
        values = []
        for level in levels:
            value = param.min + level * (param.max - param.min)
            outcome = bench.run(primitive.name, {**others, param.name: value})
            if outcome.fell:
                problems.append(f"{name}.{primitive.name}({param.name}={value:.3g}) fell")
                return problems
            values.append(_signed(outcome, effect, side))
        where = f"{name}.{primitive.name}: {effect} over {param.name} = {np.round(values, 4)}"
        if values[-1] <= 0.0:
            problems.append(f"{where} does not go the named way")
        if np.any(np.diff(values) <= 0.0) or values[-1] - values[0] < MIN_EFFECT[effect]:
            problems.append(f"{where} does not grow with it")
    return problems


def _check_determinism(spec: spec_mod.RobotSpec, approach: list[PrimitiveSpec]) -> list[str]:
    poses = []
    for _ in range(2):
        bench = Bench(spec, seed=7)
        try:
            for primitive in approach[:3]:
                bench.run(primitive.name, {p.name: p.max for p in primitive.params})
            xy, yaw = bench.planar_pose()
            poses.append((*xy, yaw))
        finally:
            bench.close()
    if poses[0] != poses[1]:
        return [f"{spec.name}: same commands, different poses {poses[0]} vs {poses[1]}"]
    return []


def humanoid_specs() -> list[spec_mod.RobotSpec]:
    """Every humanoid spec in ``sim/robots/``."""
    specs = [spec_mod.load(path) for path in sorted(spec_mod.ROBOTS_DIR.glob("*.toml"))]
    return [s for s in specs if s.kind == "humanoid"]


def main() -> int:
    """Check every humanoid spec; print the problems; exit 1 if there are any."""
    failed = 0
    for spec in humanoid_specs():
        problems = check_spec(spec)
        print(f"{spec.name}: {'ok' if not problems else f'{len(problems)} problems'}")
        for problem in problems:
            print(f"  {problem}")
        failed += bool(problems)
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
