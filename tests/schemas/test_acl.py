"""The access rules are data and agree with the topic table: every key family has exactly the
publishers the topic table names, each brain service's keys are its robot's own, and
identities read back from their common names."""

from __future__ import annotations

import pytest

from schemas import acl
from schemas.topics import BRAIN_SERVICES, TOPICS


def test_every_key_family_has_exactly_the_topic_tables_publishers() -> None:
    for topic in TOPICS:
        if topic.name == "health":  # every service answers its own: see own_keys
            continue
        table = {acl.kind_of(s) for s in topic.publishers}
        rules = {kind for kind, families in acl.PUBLISHES.items() if topic.name in families}
        assert rules == table, topic.name
    named = {name for families in acl.PUBLISHES.values() for name in families}
    assert named <= {t.name for t in TOPICS}, "the rules name only real families"


def test_a_brain_service_may_put_only_its_own_robots_keys_of_its_own_families() -> None:
    for service in BRAIN_SERVICES:
        for key in acl.put_keys(service, "hoap1"):
            assert key.split("/")[2:4] == ["robot", "hoap1"], key
    assert acl.put_keys("vision", "hoap1") == ["vm/*/robot/hoap1/vision/cues"]
    assert "vm/*/robot/hoap1/cmd" not in acl.put_keys("behavior", "hoap1")
    assert not any("hoap1" in k or "camera" in k for k in acl.put_keys("experimenter"))
    assert "vm/*/robot/*/camera" in acl.put_keys("sim")
    assert acl.own_keys("learner", "hoap1") == [
        "vm/*/alive/learner/hoap1",
        "vm/*/health/learner/hoap1",
    ]


def test_identities_and_their_common_names() -> None:
    assert acl.identity("selector", "hoap2") == "selector-hoap2"
    assert acl.parse_identity("selector-hoap2") == ("selector", "hoap2")
    assert acl.parse_identity("sim") == ("sim", "")
    for bad in ("vision", "robot-hoap1", "sim-hoap1", "brain-hoap1"):
        with pytest.raises(ValueError, match="no identity"):
            acl.parse_identity(bad)
    assert len(acl.identities(("hoap1", "hoap2"))) == 3 + 2 * len(BRAIN_SERVICES)
    block = acl.access_control([("sim", ""), ("vision", "hoap1")], ["router-a"])
    assert block["default_permission"] == "deny"
    assert [s["cert_common_names"] for s in block["subjects"]] == [
        ["router-a"],
        ["sim"],
        ["vision-hoap1"],
    ]
