"""Linux network namespaces for multi-host tests: one per host, each with its own address on a
private bridge (in a namespace of its own), and one address for the test itself. Nothing is
routed anywhere else; everything is torn down at the end, even when the test fails."""

from __future__ import annotations

import os
import shutil
import subprocess
from collections.abc import Iterator
from contextlib import contextmanager

PREFIX = "vmt"
SUBNET = "10.77.0"


def _ip(*args: str) -> None:
    subprocess.run(["ip", *args], check=True, capture_output=True, text=True)


def unavailable() -> str | None:
    """Why namespaces cannot be made here, or None when they can."""
    if os.geteuid() != 0:
        return "network namespaces need root"
    if shutil.which("ip") is None:
        return "no `ip` command (iproute2)"
    probe = f"{PREFIX}-probe"
    try:
        _ip("netns", "add", probe)
        _ip("netns", "del", probe)
    except subprocess.CalledProcessError as exc:
        return f"ip netns add failed: {exc.stderr.strip()}"
    return None


def _teardown(names: list[str]) -> None:
    for name in names:
        subprocess.run(["ip", "netns", "del", name], capture_output=True)
    subprocess.run(["ip", "link", "del", f"{PREFIX}-test"], capture_output=True)


@contextmanager
def namespaces(hosts: list[str]) -> Iterator[dict[str, tuple[str, str]]]:
    """A namespace and an address per host: host → (namespace, address); the test's own
    address is ``SUBNET.1``."""
    hub = f"{PREFIX}-hub"
    made = [hub]
    found: dict[str, tuple[str, str]] = {}
    try:
        _ip("netns", "add", hub)
        _ip("-n", hub, "link", "add", "br0", "type", "bridge")
        _ip("-n", hub, "link", "set", "br0", "up")
        ends = [(f"{PREFIX}-{i}", host) for i, host in enumerate(hosts)]
        for i, (ns, host) in enumerate(ends):
            made.append(ns)
            _ip("netns", "add", ns)
            _ip("-n", ns, "link", "set", "lo", "up")
            veth = ("type", "veth", "peer", "name", f"p{i}", "netns", hub)
            _ip("link", "add", f"e{i}", "netns", ns, *veth)
            _ip("-n", ns, "addr", "add", f"{SUBNET}.{i + 2}/24", "dev", f"e{i}")
            _ip("-n", ns, "link", "set", f"e{i}", "up")
            _ip("-n", hub, "link", "set", f"p{i}", "master", "br0", "up")
            found[host] = (ns, f"{SUBNET}.{i + 2}")
        _ip("link", "add", f"{PREFIX}-test", "type", "veth", "peer", "name", "ptest", "netns", hub)
        _ip("addr", "add", f"{SUBNET}.1/24", "dev", f"{PREFIX}-test")
        _ip("link", "set", f"{PREFIX}-test", "up")
        _ip("-n", hub, "link", "set", "ptest", "master", "br0", "up")
        yield found
    finally:
        _teardown(made)
