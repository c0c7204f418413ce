"""The face-to-face pass (pass paper §2, Fig. 15): two humanoids, each with its own brain (vision,
learner, selector, behavior), in one sim; the experimenter only says "play" and referees.

The graph is the compose file's pass processes, written for the pair
(:mod:`orchestrator.rally.graph`), on world ``rally`` over a private zenoh router. Each brain
loads its robot's stored models; the experimenter sends each behavior a ``pass`` task and then
only watches: the referee (:mod:`orchestrator.rally.referee`) counts passes and
round trips from ground truth, and each robot's behavior states give the modules' timeline.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

from orchestrator.rally import graph
from orchestrator.rally.pair import DEFAULT_PAIR, Pair, names
from orchestrator.rally.referee import Rally
from orchestrator.rally.views import Views
from orchestrator.trap.experiment import sole_size_m
from orchestrator.zenoh_graph import zenoh_graph
from schemas import keys
from schemas.cues import VisionCues
from schemas.learning import BehaviorState, SelectorDecision
from schemas.modules import ModuleSet, timeline_row
from schemas.referee import OverviewImage, RefereeEvent, RefereeState
from schemas.sensors import CameraImage
from schemas.tasks import TaskRequest
from services.runtime import Node
from services.runtime.node import Subscription
from sim.world import load_world

WORLD = "rally"
VIDEO_ROUND_TRIPS = 3
"""The video shows the rally up to this many round trips (and the overview's sim time)."""
SHOT_DEPTH = 4
"""Frames (and cues) of one robot that may wait at the experimenter while a shot is due: it
wants one of them, so it drops the rest rather than hold back the sim."""


@dataclass
class Play:
    """What the experimenter saw of one rally."""

    rally: Rally
    timeline: list[BehaviorState] = field(default_factory=list)
    decisions: list[SelectorDecision] = field(default_factory=list)
    """Every decision both selectors logged, in arrival order."""
    views: Views = field(default_factory=Views)
    sim_s: float = 0.0
    wall_s: float = 0.0


def variables(seed: int, store_dir: Path, modules: ModuleSet = ModuleSet.learned) -> dict[str, str]:
    """The compose variables of a rally: the sim's seed, the two robots' model store, and the
    behaviors' module set (``learned`` or the ``hand_set`` baseline)."""
    return {
        "VM_SIM_SEED": str(seed),
        "VM_PASS_STORE_DIR": str(store_dir),
        "VM_PASS_MODULES": modules,
    }


class ShotFeed:
    """Both robots' camera frames and cues, subscribed (lossy and shallow) only while a shot is
    due: the experimenter decodes a few frames for the report, not every frame of the rally."""

    def __init__(self, node: Node, views: Views, robots: tuple[str, str]) -> None:
        self.node, self.views, self.robots = node, views, robots
        self.open: list[Subscription] = []

    def sync(self) -> None:
        """Open the subscriptions when a shot falls due, close them once none is."""
        wanted = self.views.wants_frames()
        if wanted and not self.open:
            node, views = self.node, self.views
            for robot in self.robots:
                camera, cues = keys.camera(WORLD, robot), keys.cues(WORLD, robot)
                self.open += [
                    node.subscribe(camera, CameraImage, views.on_camera, False, depth=SHOT_DEPTH),
                    node.subscribe(cues, VisionCues, views.on_cues, False, depth=SHOT_DEPTH),
                ]
        elif not wanted and self.open:
            for subscription in self.open:
                subscription.close()
            self.open = []


def play(
    node: Node,
    round_trips: int,
    max_sim_s: float,
    tick: Callable[[Play], object] = lambda _: None,
    pair: Pair = DEFAULT_PAIR,
) -> Play:
    """Start both behaviors of ``pair`` and referee until the rally ends, ``round_trips`` are
    made, or ``max_sim_s`` of sim time pass; ``tick`` sees the play after every spin."""
    layout = load_world("pass")
    sole = {body.name: sole_size_m(body.spec) for body in pair}
    robots = names(pair)
    result = Play(Rally(robots, layout.field.size_m, sole))
    rally = result.rally

    def on_state(state: RefereeState) -> None:
        result.sim_s = state.stamp_s
        poses = {b.name: b for b in state.bodies}
        speed = math.hypot(*state.ball_velocity_m_s)
        rally.on_state(state.stamp_s, poses, speed)

    def on_event(event: RefereeEvent) -> None:
        if event.kind == "fall":
            rally.on_fall(event.robot)
        elif event.kind == "ball_touch":
            rally.on_touch(event.robot, event.stamp_s)

    def on_decision(decision: SelectorDecision) -> None:
        result.decisions.append(decision)
        result.views.on_decision(decision)
        if decision.outcome is None and decision.chosen.startswith("kick_"):  # a kick starts
            rally.on_kick(decision.robot, decision.stamp_s)

    def on_behavior(state: BehaviorState) -> None:
        result.timeline.append(state)
        rally.on_going(state.robot, timeline_row(state.module) == "approach")

    node.subscribe(keys.referee_state(WORLD), RefereeState, on_state)
    node.subscribe(keys.referee_event(WORLD), RefereeEvent, on_event)
    overview = node.subscribe(keys.overview(WORLD), OverviewImage, result.views.on_overview)
    shots = ShotFeed(node, result.views, robots)
    tasks = {}
    for robot in robots:
        node.subscribe(keys.decision(WORLD, robot), SelectorDecision, on_decision)
        node.subscribe(keys.behavior_state(WORLD, robot), BehaviorState, on_behavior)
        tasks[robot] = node.publisher(keys.task(WORLD, robot), TaskRequest)
    started = time.monotonic()
    for robot, publisher in tasks.items():
        publisher.put(TaskRequest(robot=robot, task="pass", episode=0))
    while not rally.ended_by and rally.round_trips < round_trips and result.sim_s < max_sim_s:
        node.spin_once(0.05)
        result.wall_s = time.monotonic() - started
        result.views.recording = rally.round_trips < VIDEO_ROUND_TRIPS
        if not result.views.recording:
            overview.close()  # the video is made
        shots.sync()
        tick(result)
    if not rally.ended_by:
        rally.ended_by = (
            f"{round_trips} round trips" if rally.round_trips >= round_trips else "sim time up"
        )
    for robot, publisher in tasks.items():
        publisher.put(TaskRequest(robot=robot, task="idle", episode=1))
    node.spin_once(0.5)
    return result


def rally_on_graph(
    seed: int,
    store_dir: Path,
    run_dir: Path,
    round_trips: int,
    max_sim_s: float,
    tick: Callable[[Play], object] = lambda _: None,
    modules: ModuleSet = ModuleSet.learned,
    pair: Pair = DEFAULT_PAIR,
) -> Play:
    """The pass graph of ``pair`` with ``store_dir``'s models and ``modules``, and one rally on
    it; the graph's compose file goes to ``run_dir``."""
    env = variables(seed, store_dir, modules)
    compose_file = graph.write(pair, run_dir)
    processes = graph.processes(pair)
    with zenoh_graph(compose_file, run_dir, WORLD, pair[0].name, processes, env) as node:
        return play(node, round_trips, max_sim_s, tick, pair)
