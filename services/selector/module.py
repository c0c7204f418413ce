"""What every module of the selector shares: one module at a time, one primitive at a time."""

from __future__ import annotations

from schemas.commands import PrimitiveCommand, PrimitiveStatus, RobotDescription
from schemas.cues import VisionCues
from schemas.learning import ModuleRequest, SelectorDecision
from services.runtime.action_driver import ActionDriver, Finished

LOOK_PRIMITIVE = "idle"
Out = PrimitiveCommand | SelectorDecision


class ModuleRunner:
    """Runs a module's primitives: each finished one's last cues go to :meth:`next`; a primitive
    that did not end ``done`` stops the module with a logged decision."""

    family = "module"
    """The module name a stop is logged under when none runs."""

    def __init__(self, description: RobotDescription, driver: ActionDriver | None = None) -> None:
        """``driver``: the one the robot's other modules use, so command numbers never repeat."""
        self.robot = description.robot
        self.width_px = description.camera.width_px
        self.height_px = description.camera.height_px
        self.driver = driver or ActionDriver(description.robot)
        self.module: str | None = None

    def on_request(self, request: ModuleRequest) -> list[Out]:
        """Start the requested module when it is this runner's; any other request stops it."""
        raise NotImplementedError

    def on_status(self, status: PrimitiveStatus) -> list[Out]:
        return self._step(self.driver.on_status(status))

    def on_cues(self, cues: VisionCues) -> list[Out]:
        return self._step(self.driver.on_cues(cues))

    def _step(self, finished: Finished | None) -> list[Out]:
        if finished is None or self.module is None:
            return []
        if finished.status.state != "done" or finished.cues is None:
            return [self._stop(f"stopped: {finished.status.state} {finished.status.reason}")]
        return self.next(finished.cues)

    def next(self, cues: VisionCues) -> list[Out]:
        """The module's next outputs on the last cues of its finished primitive."""
        raise NotImplementedError

    def _stop(self, reason: str, **fields: object) -> SelectorDecision:
        module = self.module or self.family
        self.module = None
        return SelectorDecision(robot=self.robot, module=module, reason=reason, **fields)  # type: ignore[arg-type]
