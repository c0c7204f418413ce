"""Every key expression of the bus, one function each; no key string is formatted elsewhere.

Layout: ``vm/<world>/robot/<robot>/...`` for a robot's sensors, commands and brain outputs,
``vm/<world>/sim/...`` for the sim, ``vm/<world>/referee/...`` for ground truth (never read by a
brain), ``vm/<world>/alive|health/<service>/<robot>`` for liveliness and health. Pass ``"*"``
for a chunk to get a subscription pattern.
"""

from __future__ import annotations

import re

ROOT = "vm"
_CHUNK = re.compile(r"^([A-Za-z0-9_\-.]+|\*|\*\*)$")


def _join(*chunks: str) -> str:
    for chunk in chunks:
        if not _CHUNK.match(chunk):
            raise ValueError(f"{chunk!r} is not a valid key chunk (letters, digits, _-. or *)")
    return "/".join((ROOT, *chunks))


def _robot(world: str, robot: str, *rest: str) -> str:
    return _join(world, "robot", robot, *rest)


def camera(world: str, robot: str) -> str:
    """Camera frames of a robot (sim → vision)."""
    return _robot(world, robot, "camera")


def proprio(world: str, robot: str) -> str:
    """Joint state, foot forces and tilt of a robot (sim → brain)."""
    return _robot(world, robot, "proprio")


def primitive_status(world: str, robot: str) -> str:
    """Status of the running primitive (sim → brain)."""
    return _robot(world, robot, "primitive")


def cmd(world: str, robot: str) -> str:
    """Primitive commands to a robot's body (brain → sim)."""
    return _robot(world, robot, "cmd")


def description(world: str, robot: str) -> str:
    """Queryable: the robot's body as its brain may know it (sim answers)."""
    return _robot(world, robot, "description")


def cues(world: str, robot: str) -> str:
    """Vision cues per frame (vision → the robot's brains)."""
    return _robot(world, robot, "vision", "cues")


def models(world: str, robot: str) -> str:
    """Model announcements (learner, qlearner → the robot's brains)."""
    return _robot(world, robot, "learner", "models")


def module_request(world: str, robot: str) -> str:
    """Module requests (orchestrator → selector)."""
    return _robot(world, robot, "selector", "request")


def decision(world: str, robot: str) -> str:
    """Logged primitive decisions (selector → orchestrator)."""
    return _robot(world, robot, "selector", "decision")


def behavior_state(world: str, robot: str) -> str:
    """A behaviour state machine's state (the runtime's process tests echo on it)."""
    return _robot(world, robot, "behavior", "state")


def behavior_seen(world: str, robot: str) -> str:
    """The state machine has weighed a command's last frame (behavior → selector)."""
    return _robot(world, robot, "behavior", "seen")


def team(world: str, robot: str) -> str:
    """A behavior's word to its partner: its role and its cost to reach a still ball."""
    return _robot(world, robot, "behavior", "team")


def task(world: str, robot: str) -> str:
    """Task requests (orchestrator → learner, qlearner): which behaviour to run or learn."""
    return _robot(world, robot, "task", "request")


def task_report(world: str, robot: str) -> str:
    """Episode and progress reports (learner, qlearner → orchestrator)."""
    return _robot(world, robot, "task", "report")


def clock(world: str) -> str:
    """The sim clock."""
    return _join(world, "sim", "clock")


def fixture(world: str) -> str:
    """Experimenter fixtures (orchestrator → sim); no brain publishes or reads it."""
    return _join(world, "sim", "fixture")


def fixture_ack(world: str) -> str:
    """The sim's acknowledgement of a fixture."""
    return _join(world, "sim", "fixture_ack")


def referee_state(world: str) -> str:
    """Ground-truth poses (sim referee → orchestrator, tests)."""
    return _join(world, "referee", "state")


def referee_event(world: str) -> str:
    """Ground-truth events: falls, resets, touches, collisions."""
    return _join(world, "referee", "event")


def overview(world: str) -> str:
    """The sim's overview camera of the whole field (sim → orchestrator, for videos)."""
    return _join(world, "referee", "overview")


def referee_all(world: str) -> str:
    """Everything under the referee, for recorders."""
    return _join(world, "referee", "**")


def alive(world: str, service: str, robot: str) -> str:
    """Liveliness token of a service instance."""
    return _join(world, "alive", service, robot)


def health(world: str, service: str, robot: str) -> str:
    """Queryable: counters of a service instance."""
    return _join(world, "health", service, robot)


def doctor(world: str, host: str) -> str:
    """The doctor's delivery probe put on ``host``'s router (orchestrator → orchestrator)."""
    return _join(world, "doctor", host)


def bench_small(world: str, leg: str) -> str:
    """Benchmark traffic with a small message (``leg``: ping or pong)."""
    return _join(world, "bench", "small", leg)


def bench_image(world: str, leg: str) -> str:
    """Benchmark traffic with a camera image (``leg``: ping or pong)."""
    return _join(world, "bench", "image", leg)


def everything(world: str = "*") -> str:
    """All keys of one world (or every world)."""
    return _join(world, "**")


def robot_of(key: str) -> str | None:
    """The robot a concrete robot key belongs to (``vm/<world>/robot/<robot>/...``), else None."""
    chunks = key.split("/")
    return chunks[3] if len(chunks) > 4 and chunks[0] == ROOT and chunks[2] == "robot" else None


def intersects(pattern: str, key: str) -> bool:
    """True when the concrete ``key`` matches ``pattern`` (``*`` one chunk, ``**`` any)."""

    def match(p: list[str], k: list[str]) -> bool:
        if not p:
            return not k
        if p[0] == "**":
            return any(match(p[1:], k[i:]) for i in range(len(k) + 1))
        return bool(k) and (p[0] == "*" or p[0] == k[0]) and match(p[1:], k[1:])

    return match(pattern.split("/"), key.split("/"))
