"""What every module runner of the selector shares: one module at a time, one primitive at a
time, and what it declares to the service (the modules it serves, the models it follows, its
settings section)."""

from __future__ import annotations

import logging
from typing import Any, ClassVar, Generic, TypeVar, cast

import numpy as np
from pydantic import BaseModel

from schemas.commands import PrimitiveCommand, PrimitiveStatus, RobotDescription
from schemas.cues import VisionCues
from schemas.learning import ModuleRequest, SelectorDecision
from schemas.modules import MODULES, Module, Outcome
from services.perception.cues import PARTNER_LABELS, OwnBody, receiver_px
from services.runtime.action_driver import ActionDriver, Finished
from services.runtime.model_follow import Codecs

LOOK_PRIMITIVE = "idle"
Out = PrimitiveCommand | SelectorDecision
C = TypeVar("C", bound=BaseModel)
log = logging.getLogger("visuomotor.selector")


def out_of_view(what: str) -> str:
    """The words of a module's end with ``what`` (ball, partner, pole) out of view."""
    return f"search: {what} not seen"


class ModuleRunner(Generic[C]):
    """Runs a module's primitives: each finished one's last cues go to :meth:`next`; a primitive
    that did not end ``done`` stops the module with a logged decision.

    A subclass declares ``modules`` (what it runs), ``section`` and ``settings`` (its options,
    ``--<section>.<field>`` and ``VM_SELECTOR_<SECTION>__<FIELD>``) and ``follows`` (the learned
    models it is handed, with their codecs, in :meth:`set_model`)."""

    modules: ClassVar[tuple[Module, ...]] = ()
    family: ClassVar[Module]
    """The module a stop is logged under when none runs."""
    section: ClassVar[str]
    settings: ClassVar[type[BaseModel]]
    follows: ClassVar[Codecs] = {}

    def __init__(
        self,
        description: RobotDescription,
        config: C | None = None,
        driver: ActionDriver | None = None,
        seed: int = 0,
    ) -> None:
        """``driver``: the one the robot's other modules use, so command numbers never repeat;
        ``seed``: the selector's, for what the module draws at random."""
        self.robot = description.robot
        self.width_px = description.camera.width_px
        self.height_px = description.camera.height_px
        self.config: C = config if config is not None else cast(C, self.settings())
        self.driver = driver or ActionDriver(description.robot)
        self.seed = seed
        self.module: Module | None = None
        self.own = OwnBody()
        """Where the robot sees itself (its approach maps' :attr:`ApproachMaps.own_body`, for a
        runner that follows them), so its own legs are never taken for the partner."""
        self.setup(description)

    def setup(self, description: RobotDescription) -> None:
        """The runner's own state, once the shared fields are set."""

    def set_model(self, name: str, model: Any) -> None:
        """A newer version of one of the models in ``follows``."""

    def on_request(self, request: ModuleRequest, latest: VisionCues | None = None) -> list[Out]:
        """Start the requested module when it is this runner's; any other request stops it.
        ``latest``: the last frame of the last command, for a runner that decides at once."""
        raise NotImplementedError

    def partner_in(self, cues: VisionCues) -> np.ndarray | None:
        """The partner in the pass: its knees' centre, the robot's own legs left out."""
        return receiver_px(cues, PARTNER_LABELS, self.height_px, self.own)

    def seen(self, cues: VisionCues) -> None:
        """Any frame of the robot's, whichever module runs."""

    def on_status(self, status: PrimitiveStatus) -> list[Out]:
        return self._step(self.driver.on_status(status))

    def on_cues(self, cues: VisionCues) -> list[Out]:
        return self._step(self.driver.on_cues(cues))

    def _step(self, finished: Finished | None) -> list[Out]:
        if finished is None or self.module is None:
            return []
        if finished.status.state != "done" or finished.cues is None:
            why = f"stopped: {finished.status.state} {finished.status.reason}"
            return [self._stop(Outcome.primitive_failed, why)]
        return self.next(finished.cues)

    def next(self, cues: VisionCues) -> list[Out]:
        """The module's next outputs on the last cues of its finished primitive."""
        raise NotImplementedError

    def _stop(self, outcome: Outcome, reason: str, **fields: Any) -> SelectorDecision:
        """End the running module with ``outcome``, logged with ``reason``."""
        module = self.module or self.family
        self.module = None
        if outcome not in MODULES[module].outcomes:  # the behavior has no transition for it
            log.warning("%s: %s ended %s, not one of its outcomes", self.robot, module, outcome)
        return SelectorDecision(
            robot=self.robot, module=module, reason=reason, outcome=outcome, **fields
        )
