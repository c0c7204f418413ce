"""Stages 1–4 of the motion sketch as experiment phases, and their evaluation.

Learning starts are drawn from ``seed``; evaluation starts from a different stream
(``seed + 10_007``), so no evaluated start was seen while learning. Pursuit and obstacle
tracking are learned from easy missions first (Asada et al.'s "learning from easy missions"):
the start distance and heading error grow with the episode index until they span the
evaluation's range, and so does an episode's time limit.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from orchestrator.sketch.experiment import Episode, Experimenter, Start
from orchestrator.sketch.layout import FIELD_HALF_M, SHUTTLE, TARGET_XY_M
from schemas.tasks import Task
from services.models.motion_basis import MotionBasis
from services.models.names import BASIS_MODEL
from services.runtime.model_store import ModelStore

#: How far a start keeps from the walls.
MARGIN_M = 0.35
EVAL_SALT = 10_007
#: The shuttle's back-and-forth travel and the speed learning meets.
SHUTTLE_TRAVEL_M, SHUTTLE_M_S = SHUTTLE.travel_m, SHUTTLE.speed_m_s
#: The least distance from the shuttle's line to the target in coordination starts.
SHUTTLE_CLEAR_M = 0.6


@dataclass(frozen=True)
class Budget:
    """How much experience each stage gets; the defaults fit the 10-minute goal."""

    wander_actions: int = 400
    pursuit_episodes: int = 120
    pursuit_min_s: float = 10.0
    """An easy mission's time limit; it grows with the difficulty up to ``pursuit_max_s``."""
    pursuit_max_s: float = 30.0
    tracking_episodes: int = 30
    tracking_min_s: float = 8.0
    tracking_max_s: float = 15.0
    eval_episodes: int = 10
    pursuit_eval_s: float = 60.0
    avoid_eval_s: float = 15.0
    coordinate_eval_s: float = 60.0
    shuttle_m_s: float = SHUTTLE_M_S
    """The shuttle's speed in the evaluation's avoidance and coordination starts (learning
    always meets the world's): slower, it shows what collisions a crossing mover causes."""


Progress = Callable[[str, int], Callable[[int], None]]
"""progress(stage name, total) → advance(n): rich bars in the CLI, nothing in tests."""


def _inside(xy: tuple[float, float]) -> bool:
    return all(abs(v) <= half - MARGIN_M for v, half in zip(xy, FIELD_HALF_M, strict=True))


def _bearing(from_xy: tuple[float, float], to_xy: tuple[float, float]) -> float:
    return math.atan2(to_xy[1] - from_xy[1], to_xy[0] - from_xy[0])


def pursuit_start(rng: np.random.Generator, difficulty: float) -> Start:
    """Robot at 0.27…(0.27 + 2.2·d) m from the target (contact at 0.21 m), heading error up
    to (0.3 + 2.84·d) rad: the easiest missions are two forward actions from a touch."""
    while True:
        distance = rng.uniform(0.27, 0.27 + 2.2 * difficulty)
        around = rng.uniform(-math.pi, math.pi)
        xy = (
            TARGET_XY_M[0] + distance * math.cos(around),
            TARGET_XY_M[1] + distance * math.sin(around),
        )
        if _inside(xy):
            break
    error = rng.uniform(-1.0, 1.0) * (0.3 + (math.pi - 0.3) * difficulty)
    return Start(xy, _bearing(xy, TARGET_XY_M) + error)


def _ahead(xy: tuple[float, float], yaw: float, along: float, side: float) -> tuple[float, float]:
    return (
        xy[0] + along * math.cos(yaw) - side * math.sin(yaw),
        xy[1] + along * math.sin(yaw) + side * math.cos(yaw),
    )


def _clear_of_target(xy: tuple[float, float], gap_m: float) -> bool:
    return math.dist(xy, TARGET_XY_M) > gap_m


def obstacle_start(
    rng: np.random.Generator,
    moving: bool,
    distance: tuple[float, float],
    shuttle_m_s: float = SHUTTLE_M_S,
) -> Start:
    """Robot with a box (or the crossing shuttle) ahead at ``distance`` metres."""
    while True:
        xy = (rng.uniform(-2.0, 1.0), rng.uniform(-2.0, 2.0))
        yaw = rng.uniform(-math.pi, math.pi)
        along = rng.uniform(*distance)
        if moving:
            origin = _ahead(xy, yaw, along, -0.6)
            obstacle = ("shuttle", (*origin, shuttle_m_s, yaw + math.pi / 2))
            end = _ahead(xy, yaw, along, 0.6)
            spots = [origin, end]
        else:
            spot = _ahead(xy, yaw, along, rng.uniform(-0.12, 0.12))
            obstacle = ("box", (*spot, 0.0, 0.0))
            spots = [spot]
        clear = all(_inside(p) and _clear_of_target(p, 0.5) for p in [xy, *spots])
        if clear and _clear_of_target(xy, 0.6):
            return Start(xy, yaw, {obstacle[0]: obstacle[1]})


def coordination_start(rng: np.random.Generator, shuttle_m_s: float = SHUTTLE_M_S) -> Start:
    """A far start with the box on the way to the target and the shuttle crossing that way."""
    while True:
        base = pursuit_start(rng, 1.0)
        distance = math.dist(base.robot_xy_m, TARGET_XY_M)
        if distance < 1.4:
            continue
        yaw = _bearing(base.robot_xy_m, TARGET_XY_M)
        # The shuttle crosses at least 0.6 m before the target: a robot touching the target
        # reaches 0.34 m back from its axis, and the shuttle's 0.2 m body must not sweep it;
        # the box stands at least 0.35 m before the shuttle's line, out of its way.
        along = min(distance * 0.8, distance - SHUTTLE_CLEAR_M)
        box_along = min(distance * rng.uniform(0.4, 0.6), along - 0.35)
        box = _ahead(base.robot_xy_m, yaw, box_along, rng.uniform(-0.1, 0.1))
        cross = _ahead(base.robot_xy_m, yaw, along, -0.6)
        if all(_inside(p) for p in (box, cross, _ahead(base.robot_xy_m, yaw, along, 0.6))):
            heading = yaw + rng.uniform(-0.8, 0.8)
            shuttle = (*cross, shuttle_m_s, yaw + math.pi / 2)
            obstacles = {"box": (*box, 0.0, 0.0), "shuttle": shuttle}
            return Start(base.robot_xy_m, heading, obstacles)


@dataclass
class StageOne:
    """Stage 1's basis and its check against the referee."""

    basis: MotionBasis
    true_yaw_rate_rad_s: np.ndarray
    true_forward_m_s: np.ndarray
    corr_rotation: float
    corr_translation: float
    rotation_component: int


def check_basis(basis: MotionBasis, truth: dict[str, tuple[float, float]]) -> StageOne:
    """|corr| of a1, a2 with the true yaw rate and forward speed, for the better pairing."""
    yaw = np.array([truth.get(a, (np.nan, np.nan))[0] for a in basis.actions])
    forward = np.array([truth.get(a, (np.nan, np.nan))[1] for a in basis.actions])
    a = basis.coefficients[:, :2]
    ok = np.isfinite(yaw)

    def corr(x: np.ndarray, y: np.ndarray) -> float:
        return float(abs(np.corrcoef(x[ok], y[ok])[0, 1]))

    pairings = [(corr(a[:, k], yaw), corr(a[:, 1 - k], forward), k) for k in (0, 1)]
    rot, trans, k = max(pairings, key=lambda p: p[0] + p[1])
    return StageOne(basis, yaw, forward, rot, trans, k)


@dataclass
class SketchResults:
    """Everything the report shows."""

    stage_one: StageOne
    pursuit_learning: list[Episode] = field(default_factory=list)
    tracking_learning: list[Episode] = field(default_factory=list)
    evaluation: dict[str, list[Episode]] = field(default_factory=dict)
    learn_wall_s: float = 0.0
    wall_s: dict[str, float] = field(default_factory=dict)
    shuttle_m_s: float = SHUTTLE_M_S
    restarts: dict[str, int] = field(default_factory=dict)
    """Services that went away during the run, and the steps run again for them."""

    def summary(self) -> dict[str, object]:
        """The eval JSON."""
        s1 = self.stage_one
        return {
            "svd": {
                "K": s1.basis.k,
                "corr_rotation": round(s1.corr_rotation, 4),
                "corr_translation": round(s1.corr_translation, 4),
                "rotation_component": s1.rotation_component + 1,
            },
            **evaluation_summary(self.evaluation),
            "shuttle_m_s": self.shuttle_m_s,
            "learn_wall_s": round(self.learn_wall_s, 1),
            "wall_s": {k: round(v, 1) for k, v in self.wall_s.items()},
            "restarts": self.restarts,
        }


def _rates(episodes: list[Episode], success: Callable[[Episode], bool]) -> dict[str, object]:
    n = max(len(episodes), 1)
    things = sorted({thing for e in episodes for thing in e.collided_with})
    return {
        "success_rate": round(sum(map(success, episodes)) / n, 3),
        "collision_rate": round(sum(e.collided for e in episodes) / n, 3),
        "episodes": len(episodes),
        # Which obstacle each collision was with (an episode can hit both).
        "collisions_with": {
            t: round(sum(t in e.collided_with for e in episodes) / n, 3) for t in things
        },
        # Collisions whose obstacle had been in the camera's view under 0.6 s (REACT_S).
        "collisions_unseen": round(sum(e.unseen_collision for e in episodes) / n, 3),
    }


def _pursuit(episodes: list[Episode]) -> dict[str, float | None]:
    touched = [e for e in episodes if e.touched]
    steps = [e.actions for e in touched]
    return {
        "success_rate": round(len(touched) / max(len(episodes), 1), 3),
        "steps_median": float(np.median(steps)) if steps else None,
        "sim_s_median": round(float(np.median([e.sim_s for e in touched])), 2) if touched else None,
        "episodes": len(episodes),
    }


def _modes(episodes: list[Episode]) -> dict[str, float]:
    """Share of the decisions per stage-4 mode (from the robot's own reports)."""
    totals: dict[str, float] = {}
    for e in episodes:
        for name, n in e.modes.items():
            mode = name.removesuffix("_actions")
            totals[mode] = totals.get(mode, 0.0) + n
    decisions = sum(totals.values()) or 1.0
    return {m: round(n / decisions, 3) for m, n in totals.items()}


def _no_collision(e: Episode) -> bool:
    return not e.collided


def _reached_safely(e: Episode) -> bool:
    return e.touched and not e.collided


def evaluation_summary(ev: dict[str, list[Episode]]) -> dict[str, object]:
    """Rates of the evaluation's parts, as the eval JSON gives them (0 episodes: not run)."""
    coordination = ev.get("coordination", [])
    return {
        "pursuit": _pursuit(ev.get("pursuit", [])),
        "avoidance": _rates(ev.get("avoidance", []), _no_collision),
        "coordination": {
            **_rates(coordination, _reached_safely),
            "touched": round(sum(e.touched for e in coordination) / max(len(coordination), 1), 3),
            "modes": _modes(coordination),
        },
        "baselines": {
            "random": {
                "pursuit": _pursuit(ev.get("random_pursuit", [])),
                "coordination": _rates(ev.get("random_coordination", []), _reached_safely),
            },
            "pursue_only": _rates(ev.get("pursue_only_coordination", []), _reached_safely),
        },
    }


@contextmanager
def _timed(wall_s: dict[str, float], name: str) -> Iterator[None]:
    started = time.monotonic()
    try:
        yield
    finally:
        wall_s[name] = time.monotonic() - started


def run_sketch(
    ex: Experimenter, store: ModelStore, seed: int, budget: Budget, progress: Progress
) -> SketchResults:
    """Learn stages 1–3 from scratch, then evaluate pursuit, avoidance and coordination."""
    rng = np.random.default_rng(seed)
    learn_started = time.monotonic()
    advance = progress("stage 1: wander", budget.wander_actions)
    ex.wander(Start((-1.0, 0.0), 0.0), budget.wander_actions, seed, advance)
    basis = store.latest(ex.robot, BASIS_MODEL, MotionBasis.from_bytes)
    if basis is None:
        raise RuntimeError("the learner announced no basis")
    results = SketchResults(check_basis(basis, ex.true_motion()))
    results.shuttle_m_s = budget.shuttle_m_s
    results.wall_s["stage1"] = time.monotonic() - learn_started

    with _timed(results.wall_s, "stage2"):
        advance = progress("stage 2: learn pursuit", budget.pursuit_episodes)
        for i in range(budget.pursuit_episodes):
            difficulty = min(1.0, i / (0.8 * budget.pursuit_episodes))
            epsilon = max(0.05, 0.3 * (1.0 - i / budget.pursuit_episodes))
            start = pursuit_start(rng, difficulty)
            # Short limits for short missions: a lost easy mission wastes few actions.
            max_s = (
                budget.pursuit_min_s + (budget.pursuit_max_s - budget.pursuit_min_s) * difficulty
            )
            results.pursuit_learning.append(
                ex.episode("pursue", start, max_s, True, epsilon, seed + i)
            )
            advance(1)
    with _timed(results.wall_s, "stage3"):
        advance = progress("stage 3: learn obstacle tracking", budget.tracking_episodes)
        for i in range(budget.tracking_episodes):
            # Easy missions first here too: the obstacle fills half the view from 0.4 m.
            difficulty = min(1.0, i / (0.8 * budget.tracking_episodes))
            far = 0.55 + 0.85 * difficulty
            start = obstacle_start(rng, moving=i % 4 == 3, distance=(0.45, far))
            epsilon = max(0.05, 0.3 * (1.0 - i / budget.tracking_episodes))
            max_s = budget.tracking_min_s + (budget.tracking_max_s - budget.tracking_min_s) * (
                difficulty
            )
            results.tracking_learning.append(
                ex.episode("track_obstacle", start, max_s, True, epsilon, seed + i)
            )
            advance(1)
    ex.save_models()
    results.learn_wall_s = time.monotonic() - learn_started
    results.evaluation = evaluate(ex, seed, budget, progress, wall_s=results.wall_s)
    results.restarts = ex.restarts.summary()
    return results


#: The evaluation's parts, in the order their starts are drawn.
EVALUATIONS = (
    "pursuit",
    "avoidance",
    "coordination",
    "random_pursuit",
    "random_coordination",
    "pursue_only_coordination",
)


def evaluation_parts(text: str) -> tuple[str, ...]:
    """Comma-separated parts of :data:`EVALUATIONS` (a command line's ``--only``)."""
    only = tuple(text.split(","))
    unknown = sorted(set(only) - set(EVALUATIONS))
    if unknown:
        raise ValueError(f"unknown parts {unknown}; known: {', '.join(EVALUATIONS)}")
    return only


def evaluate(
    ex: Experimenter,
    seed: int,
    budget: Budget,
    progress: Progress,
    only: tuple[str, ...] = EVALUATIONS,
    wall_s: dict[str, float] | None = None,
) -> dict[str, list[Episode]]:
    """The evaluation's episodes by part, on the models the graph has; ``only`` some of its
    parts (every part's starts are drawn all the same, so a part meets the starts it meets in
    a full run). Each part's wall time goes into ``wall_s``."""
    evaluation: dict[str, list[Episode]] = {}
    timings = {} if wall_s is None else wall_s
    eval_rng = np.random.default_rng(seed + EVAL_SALT)
    n, mover = budget.eval_episodes, budget.shuttle_m_s
    plans: dict[str, tuple[Task, Callable[[int], Start], float]] = {
        "pursuit": ("pursue", lambda i: pursuit_start(eval_rng, 1.0), budget.pursuit_eval_s),
        "avoidance": (
            "avoid",
            lambda i: obstacle_start(eval_rng, i % 2 == 1, (0.7, 1.1), mover),
            budget.avoid_eval_s,
        ),
        "coordination": (
            "coordinate",
            lambda i: coordination_start(eval_rng, mover),
            budget.coordinate_eval_s,
        ),
        "random_pursuit": ("random", lambda i: pursuit_start(eval_rng, 1.0), budget.pursuit_eval_s),
        "random_coordination": (
            "random",
            lambda i: coordination_start(eval_rng, mover),
            budget.coordinate_eval_s,
        ),
        "pursue_only_coordination": (
            "pursue",
            lambda i: coordination_start(eval_rng, mover),
            budget.coordinate_eval_s,
        ),
    }
    for name in EVALUATIONS:
        task, make_start, max_s = plans[name]
        if name not in only:
            for i in range(n):
                make_start(i)
            continue
        with _timed(timings, f"eval_{name}"):
            advance = progress(f"eval: {name}", n)
            episodes = evaluation.setdefault(name, [])
            for i in range(n):
                episodes.append(
                    ex.episode(
                        task,
                        make_start(i),
                        max_s,
                        seed=seed + EVAL_SALT + i,
                        stop_on_collision=False,
                    )
                )
                advance(1)
    return evaluation


def save_json(results: SketchResults, path: Path) -> None:
    """report.json: the summary and every episode."""
    import json

    data = {
        "summary": results.summary(),
        "episodes": {
            "pursuit_learning": [asdict(e) for e in results.pursuit_learning],
            "tracking_learning": [asdict(e) for e in results.tracking_learning],
            **{k: [asdict(e) for e in v] for k, v in results.evaluation.items()},
        },
    }
    path.write_text(json.dumps(data, indent=1, default=float))
