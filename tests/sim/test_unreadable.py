"""A command that does not fit its schema is refused when its seq can be read, else dropped."""

from __future__ import annotations

from typing import Any

import msgpack
import pytest

from schemas import keys
from schemas.codec import MAX_PAYLOAD_BYTES, encode
from schemas.commands import PrimitiveCommand
from sim.unreadable import refusal

KEY = keys.cmd("w", "hoap1")


def _packed(**fields: Any) -> bytes:
    return bytes(msgpack.packb({"robot": "hoap1", "primitive": "walk", **fields}))


def test_a_nan_parameter_is_refused_with_the_commands_seq() -> None:
    status = refusal(KEY, _packed(seq=5, params={"stride": float("nan")}))
    assert status is not None
    assert (status.robot, status.command_seq, status.primitive) == ("hoap1", 5, "walk")
    assert status.state == "refused"
    assert status.reason.startswith("invalid: PrimitiveCommand.params.stride")


def test_a_left_out_seq_is_the_schemas_default() -> None:
    status = refusal(KEY, _packed(params={"stride": float("inf")}))
    assert status is not None and status.command_seq == 0


def test_the_robot_comes_from_the_key_and_a_long_primitive_is_cut() -> None:
    status = refusal(KEY, msgpack.packb({"seq": 3, "robot": "no/robot", "primitive": "p" * 999}))
    assert status is not None and status.robot == "hoap1" and status.primitive == "p" * 64


@pytest.mark.parametrize(
    "payload",
    [
        b"\x93garbage",
        msgpack.packb([1, 2, 3]),
        msgpack.packb({1: 2}),
        _packed(seq=-1, params={"stride": float("nan")}),
        _packed(seq=True, params={"stride": float("nan")}),
        _packed(seq="4", params={"stride": float("nan")}),
        b"\x00" * (MAX_PAYLOAD_BYTES + 1),
    ],
    ids=["undecodable", "array", "int keys", "negative", "bool", "string", "too large"],
)
def test_no_seq_to_answer_no_answer(payload: bytes) -> None:
    assert refusal(KEY, payload) is None


def test_a_valid_command_is_not_answered_here() -> None:
    assert refusal(KEY, encode(PrimitiveCommand(seq=1, robot="hoap1", primitive="walk"))) is None
