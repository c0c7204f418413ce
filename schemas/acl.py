"""Who may publish what on the bus, as data: the identities of secure mode and the key families
each may put, answer or declare a token on. Zenoh's access control enforces it on every router
(:func:`access_control`), keyed on the common name of each client's certificate.

An identity is one service: ``sim``, ``experimenter`` (probes, the doctor, the experiments),
``benchmark``, or one brain service of one robot, ``<service>-<robot>`` (``selector-hoap1``).
A brain service may put only its own robot's keys of its own families (``vision-hoap1`` only
hoap1's cues), and declare only its own liveliness token; only ``sim`` publishes sensors, the
clock and the referee; only ``experimenter`` places things and hands out tasks. Reading is open
to every identity (contract 1 limits what a brain reads; the ACL guards what it may say).
"""

from __future__ import annotations

import inspect
from typing import Any

from schemas import keys
from schemas.topics import BRAIN_SERVICES, TOPICS

PUBLISHES: dict[str, tuple[str, ...]] = {
    "sim": (
        "camera",
        "proprio",
        "primitive_status",
        "description",
        "clock",
        "fixture_ack",
        "referee_state",
        "referee_event",
        "overview",
    ),
    "vision": ("cues",),
    "learner": ("cmd", "models", "task_report"),
    "selector": ("cmd", "decision"),
    "qlearner": ("cmd", "models", "task_report"),
    "behavior": ("module_request", "behavior_state", "behavior_seen", "team"),
    "experimenter": ("module_request", "task", "fixture", "doctor"),
    "benchmark": ("bench_small", "bench_image"),
}
"""Identity kind → the topic families (names in :data:`schemas.topics.TOPICS`) it may put. A
brain service's kind is its name, and its identity also names its robot."""

KIND_OF_SERVICE = {"orchestrator": "experimenter"}
"""A topic table publisher whose identity kind is not its own name."""

READ = ["declare_subscriber", "query", "declare_liveliness_subscriber", "liveliness_query"]
"""What every identity may do anywhere under the root: listen and ask."""
SAID = ["put", "reply", "declare_queryable", "liveliness_token"]
"""What an identity says: checked where it comes in; delivered to every listener on the way
out."""


def kind_of(service: str) -> str:
    """The identity kind a service of the topic table runs as."""
    return KIND_OF_SERVICE.get(service, service)


def identity(kind: str, robot: str = "") -> str:
    """The certificate common name of an identity: ``sim``, ``selector-<robot>``, ..."""
    if kind not in PUBLISHES:
        raise ValueError(f"no identity kind {kind!r}; the kinds: {', '.join(PUBLISHES)}")
    return f"{kind}-{robot}" if kind in BRAIN_SERVICES else kind


def identities(robots: tuple[str, ...]) -> list[tuple[str, str]]:
    """Every ``(kind, robot)`` identity of a graph with these robots (every brain service of
    each)."""
    brains = [(k, r) for r in robots for k in PUBLISHES if k in BRAIN_SERVICES]
    return [(k, "") for k in PUBLISHES if k not in BRAIN_SERVICES] + brains


def parse_identity(common_name: str) -> tuple[str, str]:
    """``(kind, robot)`` of an identity's common name (the reverse of :func:`identity`)."""
    kind, _, robot = common_name.partition("-")
    if kind not in PUBLISHES or (kind in BRAIN_SERVICES) != bool(robot):
        raise ValueError(
            f"{common_name!r} is no identity: sim, experimenter, <brain service>-<robot>, ..."
        )
    return kind, robot


def _key(name: str, robot: str) -> str:
    topic = next(t for t in TOPICS if t.name == name)
    names = list(inspect.signature(topic.key).parameters)
    return topic.key(*[robot if n == "robot" and robot else "*" for n in names])


def put_keys(kind: str, robot: str = "") -> list[str]:
    """The key expressions an identity may put on (a brain service's with its robot filled
    in)."""
    return [_key(name, robot) for name in PUBLISHES[kind]]


def own_keys(kind: str, robot: str = "") -> list[str]:
    """The liveliness and health keys an identity may declare a token or a queryable on."""
    service = next((s for s, k in KIND_OF_SERVICE.items() if k == kind), kind)
    who = robot or "*"
    return [keys.alive("*", service, who), keys.health("*", service, who)]


def _rule(
    rule_id: str, messages: list[str], key_exprs: list[str], flows: tuple[str, ...] = ("ingress",)
) -> dict[str, Any]:
    return {
        "id": rule_id,
        "messages": messages,
        "flows": list(flows),
        "permission": "allow",
        "key_exprs": key_exprs,
    }


def access_control(identities: list[tuple[str, str]], routers: list[str]) -> dict[str, Any]:
    """Zenoh's ``access_control`` block for these ``(kind, robot)`` identities and the common
    names of the routers (which pass everything between hosts); all else is denied."""
    everything, both = [keys.everything()], ("ingress", "egress")
    rules = [
        _rule("read", READ, everything, both),
        _rule("deliver", SAID, everything, ("egress",)),
        _rule("route", [*READ, *SAID], everything, both),
    ]
    subjects: list[dict[str, Any]] = []
    policies: list[dict[str, Any]] = []
    if routers:
        subjects.append({"id": "routers", "cert_common_names": routers})
        policies.append({"rules": ["route"], "subjects": ["routers"]})
    for kind, robot in identities:
        name = identity(kind, robot)
        answers = own_keys(kind, robot) + ([_key("description", "")] if kind == "sim" else [])
        rules.append(_rule(f"put {name}", ["put"], put_keys(kind, robot)))
        rules.append(
            _rule(f"own {name}", ["liveliness_token", "declare_queryable", "reply"], answers)
        )
        subjects.append({"id": name, "cert_common_names": [name]})
        rules_of = ["read", "deliver", f"put {name}", f"own {name}"]
        policies.append({"rules": rules_of, "subjects": [name]})
    return {
        "enabled": True,
        "default_permission": "deny",
        "rules": rules,
        "subjects": subjects,
        "policies": policies,
    }
