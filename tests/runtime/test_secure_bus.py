"""Secure mode on loopback: `visuomotor certs` makes a CA and one certificate per identity;
`visuomotor router --secure` speaks only mutual TLS and enforces the access rules. Denied: a
client without a certificate, one from another CA, an expired one; hoap1's selector commanding
hoap2 or publishing a camera image; a brain service placing the ball, or putting another
service's keys of its own robot. Each refusal is in the router's log. Allowed: what each
identity's own keys are."""

from __future__ import annotations

import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path

import pytest
import zenoh

from orchestrator import certs
from schemas import acl
from services.runtime import zenoh_config

pytestmark = pytest.mark.zenoh
BIN = Path(sys.executable).parent


@pytest.fixture(scope="module")
def folder(tmp_path_factory: pytest.TempPathFactory) -> Path:
    here = tmp_path_factory.mktemp("certs")
    certs.make(here, ("hoap1", "hoap2"), {"local": ()}, "tls/localhost:7447")
    return here


@pytest.fixture
def router(folder: Path, free_port: int) -> Iterator[tuple[str, subprocess.Popen[str]]]:
    endpoint = f"tls/localhost:{free_port}"
    command = [str(BIN / "visuomotor"), "router", "--secure", str(folder), "--listen", endpoint]
    proc = subprocess.Popen(command, stderr=subprocess.STDOUT, stdout=subprocess.PIPE, text=True)
    try:
        assert proc.stdout is not None
        line = "?"
        while line and "listening on" not in line:  # its log comes first
            line = proc.stdout.readline()
        assert line, "the router ended before it listened"
        yield endpoint, proc
    finally:
        proc.terminate()
        proc.wait(10)


def _client(folder: Path, name: str, endpoint: str) -> zenoh.Session:
    return zenoh.open(zenoh_config.secure_client_config(folder, name, endpoint, 3000))


def _refused(config: zenoh.Config) -> bool:
    try:
        zenoh.open(config).close()
    except zenoh.ZError:
        return True
    return False


def test_certificates_are_signed_by_the_ca_and_checked(folder: Path, tmp_path: Path) -> None:
    assert certs.verify(folder / "selector-hoap1.pem", folder / "ca.pem") == "selector-hoap1"
    found = certs.client_identities(folder)
    assert sorted(found) == sorted(acl.identities(("hoap1", "hoap2")))
    assert ("vision", "hoap2") in found and ("sim", "") in found
    other = certs.Authority(tmp_path / "other")
    other.issue("selector-hoap1")
    with pytest.raises(ValueError, match="not signed by"):
        certs.verify(tmp_path / "other" / "selector-hoap1.pem", folder / "ca.pem")
    certs.Authority(tmp_path / "old").issue("sim", days=1, valid_from_days=-3)
    with pytest.raises(ValueError, match="not valid now"):
        certs.verify(tmp_path / "old" / "sim.pem", tmp_path / "old" / "ca.pem")


def test_clients_without_a_good_certificate_cannot_connect(
    folder: Path, tmp_path: Path, router: tuple[str, subprocess.Popen[str]]
) -> None:
    endpoint, _ = router
    plain = zenoh_config.client_config(2000)
    plain.insert_json5("connect/endpoints", f'["{endpoint}"]')
    assert _refused(plain), "no certificate"
    other = certs.Authority(tmp_path / "other")
    other.issue("selector-hoap1")
    assert _refused(
        zenoh_config.secure_client_config(tmp_path / "other", "selector-hoap1", endpoint, 2000)
    )
    expired = certs.Authority(tmp_path / "expired")
    expired.issue("selector-hoap1", days=1, valid_from_days=-3)
    (tmp_path / "expired" / "ca.pem").write_bytes((folder / "ca.pem").read_bytes())
    assert _refused(
        zenoh_config.secure_client_config(tmp_path / "expired", "selector-hoap1", endpoint, 2000)
    )
    _client(folder, "selector-hoap1", endpoint).close()  # the good one does


def test_each_identity_may_publish_only_its_own_keys(
    folder: Path, router: tuple[str, subprocess.Popen[str]]
) -> None:
    endpoint, proc = router
    experimenter = _client(folder, "experimenter", endpoint)
    brain = _client(folder, "selector-hoap1", endpoint)
    vision = _client(folder, "vision-hoap1", endpoint)
    sim = _client(folder, "sim", endpoint)
    listener = _client(folder, "experimenter", endpoint)  # hears only what the router passed
    got: list[str] = []
    listener.declare_subscriber("vm/w/**", lambda s: got.append(str(s.key_expr)))
    time.sleep(0.5)
    attempts = {
        (brain, "vm/w/robot/hoap1/cmd"): True,
        (brain, "vm/w/robot/hoap2/cmd"): False,
        (brain, "vm/w/robot/hoap1/camera"): False,
        (brain, "vm/w/sim/fixture"): False,
        (brain, "vm/w/robot/hoap1/vision/cues"): False,
        (vision, "vm/w/robot/hoap1/vision/cues"): True,
        (vision, "vm/w/robot/hoap1/cmd"): False,
        (vision, "vm/w/robot/hoap1/learner/models"): False,
        (sim, "vm/w/robot/hoap2/camera"): True,
        (sim, "vm/w/robot/hoap2/cmd"): False,
        (experimenter, "vm/w/sim/fixture"): True,
        (experimenter, "vm/w/referee/event"): False,
    }
    for session, key in attempts:
        session.put(key, b"\x80")
    time.sleep(1.0)
    for session in (experimenter, brain, vision, sim, listener):
        session.close()
    assert {k for (_, k), allowed in attempts.items() if allowed} == set(got)
    proc.terminate()
    log, _ = proc.communicate(timeout=10)
    for (_, key), allowed in attempts.items():
        if not allowed:
            assert f"unauthorized to Put (ingress) on {key}" in log, key


def test_a_liveliness_token_is_only_its_own_identitys(
    folder: Path, router: tuple[str, subprocess.Popen[str]]
) -> None:
    """hoap1's selector cannot pretend to be hoap2's, nor hoap1's learner; nor the
    experimenter the sim."""
    endpoint, _ = router
    brain = _client(folder, "selector-hoap1", endpoint)
    experimenter = _client(folder, "experimenter", endpoint)
    listener = _client(folder, "sim", endpoint)
    tokens = {
        (brain, "vm/w/alive/selector/hoap1"): True,
        (brain, "vm/w/alive/selector/hoap2"): False,
        (brain, "vm/w/alive/learner/hoap1"): False,
        (experimenter, "vm/w/alive/sim/all"): False,
        (experimenter, "vm/w/alive/orchestrator/hoap1"): True,
    }
    held = [session.liveliness().declare_token(key) for session, key in tokens]
    time.sleep(0.5)
    seen = {
        str(r.ok.key_expr) for r in listener.liveliness().get("vm/w/alive/**", timeout=1.0) if r.ok
    }
    for token in held:
        token.undeclare()
    for session in (brain, experimenter, listener):
        session.close()
    assert seen == {key for (_, key), allowed in tokens.items() if allowed}
