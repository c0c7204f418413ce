"""A tiny service for the process tests: echoes ModuleRequests back as BehaviorStates."""

from __future__ import annotations

import sys

from schemas import keys
from schemas.learning import BehaviorState, ModuleRequest
from services.runtime import Node, ZenohBus, zenoh_config


def main(listen: str) -> None:
    node = Node(ZenohBus(zenoh_config.peer_config([listen], [])), "behavior", "hoap1", "t")
    node.install_signal_handlers()
    out = node.publisher(keys.behavior_state("t", "hoap1"), BehaviorState)

    def answer(request: ModuleRequest) -> None:
        out.put(BehaviorState(seq=request.seq, robot="hoap1", module=request.module, state="ok"))

    node.subscribe(keys.module_request("t", "hoap1"), ModuleRequest, answer)
    with node:
        node.spin()


if __name__ == "__main__":
    main(sys.argv[1])
