"""The qlearner service: a thin adapter around :class:`SketchAgent` for one mobile robot.

It reads its robot's cues, primitive status, description, the learner's model announcements
and task requests (contract 1); it publishes commands and episode reports; on a ``save`` task
it writes its Q-tables to the model store and announces them. On start it reloads the latest
basis and Q-tables from the store, so a restarted qlearner goes on where it was.
Run: ``python -m services.qlearner --world W --robot R --store-dir D``.
"""

from __future__ import annotations

import logging
from pathlib import Path

from pydantic import Field
from pydantic_settings import SettingsConfigDict

from schemas.commands import RobotDescription
from services.models.motion_basis import MotionBasis
from services.models.names import BASIS_MODEL, q_model
from services.models.q_table import QTable
from services.qlearner.core import TABLES, SketchAgent
from services.qlearner.movers import MoverGuard
from services.runtime import BrainSettings, Node, open_node
from services.runtime.model_follow import follow_models
from services.runtime.model_store import ModelStore
from services.runtime.outbox import Outbox

log = logging.getLogger("visuomotor.qlearner")


class QLearnerSettings(BrainSettings):
    """Settings of the qlearner (env prefix ``VM_QLEARNER_``)."""

    model_config = SettingsConfigDict(env_prefix="VM_QLEARNER_", extra="forbid")

    store_dir: Path = Field(default=Path("models"), description="Root of the model store.")
    replay_sweeps: int = Field(default=60, ge=0, description="Replay sweeps per learning episode.")


class QLearnerService:
    """Binds the agent to the bus and the store; ``guard_type`` is the agent's mover guard."""

    def __init__(
        self,
        node: Node,
        settings: QLearnerSettings,
        description: RobotDescription,
        guard_type: type[MoverGuard] = MoverGuard,
    ):
        self.robot = node.robot
        self.agent = SketchAgent(
            description, replay_sweeps=settings.replay_sweeps, guard_type=guard_type
        )
        self.store = ModelStore(settings.store_dir)
        self._reload()
        codecs = {BASIS_MODEL: MotionBasis.from_bytes}
        follow_models(node, self.store, codecs, lambda _name, basis: self.agent.set_basis(basis))
        Outbox(node, settings.store_dir).run_tasks(self.agent)

    def _reload(self) -> None:
        """Its own Q-tables as the store has them (the basis comes with the models it follows)."""
        for task in TABLES:
            table = self.store.latest(self.robot, q_model(task), self._table)
            if table is not None:
                self.agent.tables[task] = table
                log.info("qlearner: reloaded %s", q_model(task))

    def _table(self, payload: bytes) -> QTable:
        """A stored Q-table, refused unless it has this robot's actions."""
        return QTable.from_bytes(payload, actions=len(self.agent.actions))


def main(settings: QLearnerSettings | None = None) -> None:
    """Wait for the description, then behave and learn as task requests say."""
    settings = settings or QLearnerSettings()
    with open_node("qlearner", settings) as node:
        description = node.robot_description(settings.description_timeout_s)
        QLearnerService(node, settings, description)
        node.spin()
