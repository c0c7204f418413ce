"""A scenario's services in one process on the in-memory bus, stepped in turn by one thread.

The same service adapters as the compose graph, so an experiment gives the bytes the zenoh
graph gives for a seed, with no zenoh (tests; ``--in-process``). Every node declares its
liveliness token at once, so the sim waits for every brain however long it takes, as over
zenoh; the sim's wall clock for robots without a brain is the count of rounds.
"""

from __future__ import annotations

from collections.abc import Callable

from services.runtime import MemoryBroker, MemoryBus, Node
from sim.service import SimService, SimSettings, build_core

ROUND_S = 0.001
"""One round on the sim's wall clock (its 10 s silent timeout: 10 k rounds)."""


class InProcessGraph:
    """The sim of ``sim_settings`` on a fresh broker; a scenario adds its brains' nodes."""

    def __init__(self, sim_settings: SimSettings) -> None:
        self.broker = MemoryBroker()
        self.world = sim_settings.world
        self.nodes: list[Node] = []
        self.builds: dict[str, tuple[str, Callable[[Node], object]]] = {}
        self.rounds = 0
        self.core = build_core(sim_settings, wall_clock_s=lambda: self.rounds * ROUND_S)
        self.sim = SimService(self.node("sim", "all"), self.core)

    def node(self, service: str, robot: str) -> Node:
        """A new service instance on this graph's bus."""
        made = Node(MemoryBus(self.broker), service, robot, self.world)
        made.ready()
        self.nodes.append(made)
        return made

    def brain(self, service: str, robot: str, build: Callable[[Node], object]) -> None:
        """A service built by ``build(node)`` on a new node (and again by :meth:`restart`)."""
        self.builds[service] = (robot, build)
        build(self.node(service, robot))

    def kill(self, service: str) -> None:
        """Stop a service as a crash would: its token and subscriptions go, its state is lost."""
        node = next(n for n in self.nodes if n.service == service)
        self.nodes.remove(node)
        node.close()

    def restart(self, service: str) -> None:
        """Start a killed service afresh (it reloads what it stored, as a restarted process)."""
        robot, build = self.builds[service]
        build(self.node(service, robot))

    def pump(self) -> None:
        """One round: the sim ticks once if it may, then every service handles what arrived."""
        self.rounds += 1
        self.sim.run_once(wait_s=0.0)
        for node in self.nodes[1:]:
            node.drain()

    def close(self) -> None:
        for node in self.nodes:
            node.close()
        self.core.close()
