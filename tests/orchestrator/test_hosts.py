"""One humanoid's approach split over three hosts: `visuomotor up --hosts F --host H` on each
(three routers, connected to each other), the sim on one, the vision on another, the learner
and selector on the third. On loopback the hosts are three ports; where the test may make
Linux network namespaces, each host is a namespace with its own address and network stack.
The episode is the same as on one host, and each host's router is healthy only once the
doctor's delivery check passed."""

from __future__ import annotations

import json
import os
import subprocess
from collections.abc import Callable, Iterator
from contextlib import AbstractContextManager, ExitStack, contextmanager
from pathlib import Path

import pytest

from orchestrator import hosts
from orchestrator.approach.experiment import Placement, Rig, approach_trial
from orchestrator.approach.graph import PROCESSES, WORLD, variables
from orchestrator.zenoh_graph import attached, free_port
from services.runtime import zenoh_config
from tests import netns
from tests.processes import VISUOMOTOR, hosts_file, visuomotor_up

pytestmark = [pytest.mark.slow, pytest.mark.timeout(900)]
ROBOT = "hoap1"
SPLIT = {
    "sim": [PROCESSES["sim"]],
    "eyes": [PROCESSES["vision"]],
    "brain": [PROCESSES["learner"], PROCESSES["selector"]],
}
Split = dict[str, tuple[list[str], str]]
"""Host → (the command prefix that runs a process there, its router's endpoint)."""
PLACEMENT = Placement(ball_xy_m=(0.45, 0.1), partner_xy_m=(1.2, 0.0))


def _episode(endpoint: str, monkeypatch: pytest.MonkeyPatch) -> list[dict[str, object]]:
    """One proportional approach from the fixed placement, its decisions and verdicts."""
    monkeypatch.setenv("VM_ZENOH_ENDPOINT", endpoint)
    with attached(WORLD, ROBOT, list(PROCESSES)) as node:
        height = node.robot_description().camera.height_px
        rig = Rig(node, WORLD, ROBOT, lambda: node.spin_once(0.02), height)
        trial = approach_trial(rig, "approach_proportional", PLACEMENT, max_primitives=6)
    return trial.trace


@pytest.fixture(scope="module")
def one_host(tmp_path_factory: pytest.TempPathFactory) -> list[dict[str, object]]:
    """The episode with every process on one host (one router)."""
    tmp = tmp_path_factory.mktemp("one")
    env = dict(os.environ, **variables(ROBOT, 0, tmp / "models"))
    single = f"tcp/127.0.0.1:{free_port()}"
    only = [f"--only={p}" for p in PROCESSES.values()]
    with (
        pytest.MonkeyPatch.context() as patch,
        visuomotor_up(only, dict(env, VM_ZENOH_ENDPOINT=single), tmp / "one.log"),
    ):
        return _episode(single, patch)


@contextmanager
def _loopback() -> Iterator[Split]:
    yield {name: ([], f"tcp/127.0.0.1:{free_port()}") for name in SPLIT}


@contextmanager
def _namespaces() -> Iterator[Split]:
    why = netns.unavailable()
    if why:
        pytest.skip(why)
    with netns.namespaces(list(SPLIT)) as made:
        yield {
            name: (["ip", "netns", "exec", ns], f"tcp/{address}:7447")
            for name, (ns, address) in made.items()
        }


@pytest.mark.parametrize(
    ("network", "secure"),
    [(_loopback, False), (_namespaces, False), (_loopback, True)],
    ids=["loopback", "namespaces", "loopback-secure"],
)
def test_an_approach_split_over_three_hosts_is_the_one_host_run(
    network: Callable[[], AbstractContextManager[Split]],
    secure: bool,
    one_host: list[dict[str, object]],
    tmp_path: Path,
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    env = dict(os.environ, **variables(ROBOT, 0, tmp_path / "models"))
    certs = tmp_path / "certs"
    with network() as split, ExitStack() as stack:
        path = hosts_file(tmp_path, SPLIT, {name: router for name, (_, router) in split.items()})
        layout = hosts.load(path)
        more = []
        if secure:
            make_certs = [VISUOMOTOR, "certs", str(certs), "--hosts", str(path), "--robots", ROBOT]
            subprocess.run(make_certs, check=True, capture_output=True)
            more = ["--secure", str(certs)]
            mine = zenoh_config.secure_client_json(
                certs, "experimenter", layout.secure_router("sim")
            )
            (tmp_path / "experimenter.json5").write_text(json.dumps(mine))
            monkeypatch.setenv("VM_ZENOH_CONFIG", str(tmp_path / "experimenter.json5"))
        for name, (within, _) in split.items():
            args = ["--hosts", str(path), "--host", name, *more]
            stack.enter_context(visuomotor_up(args, env, tmp_path / f"{name}.log", within))
        three_hosts = _episode(layout.host("sim").router, monkeypatch)
    assert len(one_host) > 1 and three_hosts == one_host
    for name in SPLIT:
        log = (tmp_path / f"{name}.log").read_text()
        assert "router is ready" in log, f"{name}: the delivery gate passed"
        assert ("unauthorized" in log) is secure, "secure mode's router logs its decisions"
