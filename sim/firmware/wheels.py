"""Power-wheeled steering (the motion-sketch paper): 25 actions, each wheel in {qb, sb, st, sf, qf}.

One primitive per action, no parameters, named ``<left>_<right>`` (``qf_sb``: left quick
forward, right slow back) and listed in the paper's order: action 1 is (qb, qb), action 24 is
(qf, sf), so a Q-learner can index the description's primitive list directly. Every action
lasts the spec's ``action_s``.
"""

from __future__ import annotations

from itertools import product

from schemas.commands import PrimitiveSpec
from sim.body import Body
from sim.spec import RobotSpec, SpecError

#: Wheel speed levels, slowest-backward first (the paper's action numbering).
LEVELS: tuple[str, ...] = ("qb", "sb", "st", "sf", "qf")
_MEANING = {
    "qb": "quick back",
    "sb": "slow back",
    "st": "stop",
    "sf": "slow forward",
    "qf": "quick forward",
}


def action_names() -> list[str]:
    """The 25 primitive names in the paper's order (index 0 is action 1)."""
    return [f"{left}_{right}" for left, right in product(LEVELS, LEVELS)]


class Wheels:
    """Drives the two wheel joints at the commanded levels for one action period."""

    def __init__(self, body: Body, spec: RobotSpec) -> None:
        params = spec.controller.params
        try:
            self.left_joint = str(params["left_joint"])
            self.right_joint = str(params["right_joint"])
            self.action_s = float(params["action_s"])
            quick = float(params["quick_rad_s"])
            slow = float(params["slow_rad_s"])
        except (KeyError, TypeError, ValueError) as exc:
            raise SpecError(f"{spec.name}: [controller] wheels needs {exc}") from None
        for joint in (self.left_joint, self.right_joint):
            if joint not in body.joint_index:
                raise SpecError(f"{spec.name}: [controller] names unknown joint {joint!r}")
        if not (self.action_s > 0.0 and 0.0 < slow < quick):
            raise SpecError(f"{spec.name}: wheels needs action_s > 0 and 0 < slow < quick")
        self.speed_rad_s = {"qb": -quick, "sb": -slow, "st": 0.0, "sf": slow, "qf": quick}
        self.body = body
        self.elapsed_s = 0.0
        self._specs = [
            PrimitiveSpec(
                name=name,
                module="drive",
                meaning=f"action {i + 1}: left {_MEANING[name[:2]]}, "
                f"right {_MEANING[name[3:]]} for {self.action_s:g} s",
            )
            for i, name in enumerate(action_names())
        ]
        self.stop()

    def primitives(self) -> list[PrimitiveSpec]:
        """The 25 wheel actions."""
        return list(self._specs)

    def start(self, primitive: str, params: dict[str, float]) -> None:
        """Set both wheel speeds for the named action."""
        left, right = primitive.split("_")
        self._drive(self.speed_rad_s[left], self.speed_rad_s[right])
        self.elapsed_s = 0.0

    def tick(self, dt_s: float) -> bool:
        """True once the action has lasted ``action_s``."""
        self.elapsed_s += dt_s
        return self.elapsed_s >= self.action_s - 1e-9

    def stop(self) -> None:
        """Both wheels held at zero speed."""
        self._drive(0.0, 0.0)

    def fallen(self) -> bool:
        """True when the chassis has tipped over."""
        return self.body.fallen()

    def _drive(self, left_rad_s: float, right_rad_s: float) -> None:
        self.body.command_velocities({self.left_joint: left_rad_s, self.right_joint: right_rad_s})
