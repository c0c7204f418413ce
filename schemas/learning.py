"""What learners announce and what the behaviour layer asks of the selector."""

from __future__ import annotations

from pydantic import Field

from schemas.base import Message, Name
from schemas.modules import Module, Outcome, Role


class ModelAnnouncement(Message):
    """A trained model written to the model store: where it is and how good it is."""

    robot: Name
    model_name: Name
    version: int = Field(ge=1)
    path: str = Field(description="File in the model store, relative to the store's root.")
    sha256: str = Field(pattern=r"^[0-9a-f]{64}$")
    metrics: dict[str, float] = Field(default_factory=dict)


class ModuleRequest(Message):
    """The behaviour layer asks the selector to run a module (approach, kick, trap, search)."""

    robot: Name
    module: Module
    trial: int = Field(
        default=0, ge=0, description="The experimenter's trial (it seeds a random baseline)."
    )
    max_steps: int = Field(
        default=0, ge=0, description="An approach ends after this many primitives (0: no limit)."
    )


class SelectorDecision(Message):
    """One primitive choice, logged with what led to it (eqs. 8–12 of the pass paper)."""

    robot: Name
    module: Module
    candidates: list[str] = Field(default_factory=list)
    values: dict[str, float] = Field(
        default_factory=dict,
        description="V(m_i) per candidate; for a kick, the ball's and the pole's image "
        "positions it aimed from (ball_x_px, ball_y_px, pole_x_px, pole_y_px).",
    )
    chosen: str = ""
    params: dict[str, float] = Field(default_factory=dict)
    reason: str = Field(default="", description="Why, in words (for people, not for code).")
    outcome: Outcome | None = Field(
        default=None,
        description="How the module ended; none while it runs (a chosen primitive, a prediction).",
    )


class BehaviorState(Message):
    """The module state machine's current state."""

    robot: Name
    module: str
    state: str
    reason: str = ""


class BehaviorSeen(Message):
    """The state machine has weighed the last frame of a command, and asked for what it wanted
    on it: the selector decides the robot's next primitive only then (lockstep, contract 4)."""

    robot: Name
    command_seq: int = Field(ge=0, description="The command whose last frame it weighed.")
    trial: int = Field(default=0, ge=0, description="Its newest module request's trial.")


class TeamMessage(Message):
    """What a behavior tells its partner on every frame it weighs (``stamp_s`` is the frame's):
    the role it plays and its cost to reach a ball lying still in its view. The one message a
    brain reads of its partner (contract 1); it decides who goes for a loose ball."""

    robot: Name
    role: Role | None = Field(default=None, description="None: no module runs.")
    going: bool = Field(
        default=False,
        description="It goes for the ball: approaching it, backing off from it, or searching "
        "for the ball it was approaching.",
    )
    ball_cost_steps: float | None = Field(
        default=None,
        ge=0.0,
        description="Steps of the robot's own maps to the ball; None: no ball lying still in "
        "view (the ball unseen, moving, or still for less than the behavior's still_s).",
    )
