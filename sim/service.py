"""The sim on the bus: a thin adapter that maps keys to :class:`sim.core.SimCore` calls.

Commands and fixtures are handled between control ticks in the sim's own thread, so the core
needs no locks; while a robot waits for its brain the loop blocks on the bus instead of
spinning. The brains' liveliness tokens tell the lockstep which robots have a live brain to
wait for (:class:`sim.lockstep.Attendance`). ``--realtime`` sleeps so that sim time never runs
ahead of the wall clock.
"""

from __future__ import annotations

import logging
import time
from collections.abc import Callable
from functools import partial

from pydantic import Field
from pydantic_settings import SettingsConfigDict

from schemas import keys
from schemas.base import Message
from schemas.commands import PrimitiveCommand, PrimitiveStatus, SimFixture
from services.runtime import Node, Publisher, ServiceSettings, open_node
from services.runtime.node import Salvage
from sim.core import Outgoing, SimCore, robot_placements
from sim.unreadable import refusal
from sim.world import load_world

log = logging.getLogger("visuomotor.sim")


class SimSettings(ServiceSettings):
    """Settings of the sim service (env prefix ``VM_SIM_``)."""

    model_config = SettingsConfigDict(env_prefix="VM_SIM_", extra="forbid")

    robot: str = Field(default="all", description="The sim serves every robot of its world.")
    layout: str = Field(
        default="pass", description="World layout: a name in sim/worlds/ or a TOML path."
    )
    robots: list[str] = Field(
        default=[],
        description="Robots as 'name=spec' or a spec name/path (--robot-spec); empty: the "
        "layout's robots.",
    )
    robot_spec: list[str] = Field(
        default=[],
        description="More robots from spec files (--robot-spec PATH, repeatable); added to "
        "robots, and like them they replace the layout's robots.",
    )
    in_order: bool = Field(
        default=False,
        description="The robots take the layout's placements in the order given, whatever "
        "their names (else a robot the layout names keeps its own).",
    )
    seed: int = Field(default=0, ge=0, description="One seed gives one run (texture, layout).")
    realtime: bool = Field(default=False, description="Pace sim time to the wall clock.")
    gui: bool = Field(default=False, description="Open a pybullet window.")
    silent_timeout_s: float = Field(
        default=10.0, gt=0.0, description="Wall seconds a waiting brain may stay silent."
    )
    startup_timeout_s: float = Field(
        default=60.0, gt=0.0, description="Wall seconds to wait for a brain's first command."
    )
    max_primitive_s: float = Field(
        default=20.0, gt=0.0, description="Sim seconds after which a primitive is stopped."
    )
    hold_s: float = Field(
        default=0.5, gt=0.0, description="Sim seconds of safe stop given to a silent brain."
    )
    overview_hz: float = Field(
        default=0.0, ge=0.0, description="Overview camera frames per sim second (0: none)."
    )
    overview_s: float = Field(
        default=120.0, gt=0.0, description="Sim seconds from the start the overview covers."
    )


def build_core(
    settings: SimSettings, wall_clock_s: Callable[[], float] = time.monotonic
) -> SimCore:
    """The core the settings describe."""
    robots = [*settings.robots, *settings.robot_spec]
    world = robot_placements(load_world(settings.layout), robots, settings.in_order)
    return SimCore(
        world,
        seed=settings.seed,
        world_name=settings.world,
        wall_clock_s=wall_clock_s,
        silent_timeout_s=settings.silent_timeout_s,
        startup_timeout_s=settings.startup_timeout_s,
        max_primitive_s=settings.max_primitive_s,
        hold_s=settings.hold_s,
        gui=settings.gui,
        overview_period_s=1.0 / settings.overview_hz if settings.overview_hz else 0.0,
        overview_until_s=settings.overview_s,
    )


class SimService:
    """Binds a core to a node: subscriptions, the description queryables, publishing."""

    def __init__(self, node: Node, core: SimCore, realtime: bool = False) -> None:
        self.node = node
        self.core = core
        self.realtime = realtime
        self._publishers: dict[str, Publisher[Message]] = {}
        core.wanted = node.bus.wanted
        for key in core.optional_keys():
            node.bus.wanted(key)  # declares its publisher: zenoh knows the readers by the start
        world = core.world_name
        unreadable = Salvage(refusal, self._on_unreadable)
        for robot in core.robots:
            node.subscribe(
                keys.cmd(world, robot),
                PrimitiveCommand,
                self._on_command(robot),
                salvage=unreadable,
            )
            node.serve(keys.description(world, robot), partial(core.description, robot))
        node.subscribe(keys.fixture(world), SimFixture, self._on_fixture)
        node.bus.watch_alive(keys.alive(world, "*", "*"), self._on_alive)
        self._wall_start_s = time.monotonic()
        self._sim_start_s = core.sim_time_s
        self.publish([core.referee_state()])

    def _on_command(self, robot: str) -> Callable[[PrimitiveCommand], None]:
        def handle(cmd: PrimitiveCommand) -> None:
            self.publish(self.core.command(cmd, robot))

        return handle

    def _on_unreadable(self, status: PrimitiveStatus) -> None:
        """Answer a command that did not validate (counted and logged by the node)."""
        self.publish(
            self.core.refuse(status.robot, status.command_seq, status.primitive, status.reason)
        )

    def _on_alive(self, key: str, alive: bool) -> None:
        """A service's liveliness token came or went (in the transport's thread)."""
        *_, service, robot = key.split("/")
        if robot in self.core.robots and service != "sim":
            self.core.lockstep.attendance.update(robot, service, alive)

    def _on_fixture(self, fixture: SimFixture) -> None:
        self.publish(self.core.fixture(fixture))

    def publish(self, out: Outgoing) -> None:
        """Put every message on its key."""
        for key, message in out:
            publisher = self._publishers.get(key)
            if publisher is None:
                publisher = self.node.publisher(key, type(message))
                self._publishers[key] = publisher
            publisher.put(message)

    def run_once(self, wait_s: float = 0.01) -> bool:
        """Handle what arrived, advance one tick if allowed; True when the sim advanced."""
        self.node.drain()
        before = self.core.sim_time_s
        self.publish(self.core.step())
        advanced = self.core.sim_time_s > before
        if not advanced:
            self.node.spin_once(timeout_s=wait_s)
        elif self.realtime:
            ahead_s = (self.core.sim_time_s - self._sim_start_s) - (
                time.monotonic() - self._wall_start_s
            )
            if ahead_s > 0:
                time.sleep(ahead_s)
        return advanced

    def run(self) -> None:
        """Until the node is stopped (SIGINT/SIGTERM)."""
        self.node.ready()
        while not self.node.stop_event.is_set():
            self.run_once()


def main(settings: SimSettings | None = None) -> None:
    """Run the sim service until SIGINT/SIGTERM."""
    settings = settings or SimSettings()
    core = build_core(settings)
    try:
        with open_node("sim", settings) as node:
            log.info(
                "sim: world %s, layout %s, robots %s, seed %d",
                settings.world,
                settings.layout,
                sorted(core.robots),
                settings.seed,
            )
            SimService(node, core, settings.realtime).run()
    finally:
        core.close()
