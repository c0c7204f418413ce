"""What the experimenter (orchestrator) asks of a robot's learners, and what they report back.

A task request carries no ground truth: it says which behaviour to run or learn and with what
exploration, like an experimenter pressing a button; rewards are what the robot perceives.
"""

from __future__ import annotations

from typing import Literal

from pydantic import Field

from schemas.base import Message, Name

Task = Literal[
    "idle",
    "wander",
    "pursue",
    "track_obstacle",
    "avoid",
    "coordinate",
    "random",
    "save",
    "babble",
    "calibrate",
    "kick_watch",
    "trap_calibrate",
    "trap_watch",
    "trap_train",
    "pass",
]


class TaskRequest(Message):
    """Start a behaviour (episode ``episode``); a newer request ends the previous one."""

    robot: Name
    task: Task
    episode: int = Field(ge=0)
    learn: bool = Field(default=False, description="Update the behaviour's Q-table.")
    epsilon: float = Field(default=0.0, ge=0.0, le=1.0, description="ε of ε-greedy.")
    max_actions: int = Field(default=0, ge=0, description="Stop after this many (0: never).")
    seed: int = Field(default=0, ge=0)
    attempt: int = Field(
        default=0,
        ge=0,
        description="0, or how many times the episode was cut (a service restarted) and is "
        "run again; a repeated episode starts from the robot's state before its first try.",
    )

    def report(
        self,
        reason: str,
        actions: int = 0,
        finished: bool = True,
        metrics: dict[str, float] | None = None,
    ) -> TaskReport:
        """The answer to this request: its robot, task, episode and attempt, with an outcome."""
        return TaskReport(
            robot=self.robot,
            task=self.task,
            episode=self.episode,
            actions=actions,
            finished=finished,
            reason=reason,
            metrics=metrics or {},
            attempt=self.attempt,
        )


class TaskReport(Message):
    """An episode's end (or a learner's progress) as the robot saw it."""

    robot: Name
    task: Task
    episode: int = Field(ge=0)
    actions: int = Field(ge=0)
    reward: float = 0.0
    finished: bool = False
    reason: str = ""
    metrics: dict[str, float] = Field(default_factory=dict)
    attempt: int = Field(default=0, ge=0, description="The request's attempt this reports on.")
