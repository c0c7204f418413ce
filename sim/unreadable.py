"""The sim's answer to a command that does not fit its schema (a NaN parameter, a field
missing): ``refused``, so that a brain waiting on the command's seq is not left waiting."""

from __future__ import annotations

import msgpack

from schemas import keys
from schemas.codec import MAX_PAYLOAD_BYTES, DecodeError, decode
from schemas.commands import PrimitiveCommand, PrimitiveStatus

#: The longest ``primitive`` echoed back from an unreadable command.
MAX_ECHO = 64


def refusal(key: str, payload: bytes) -> PrimitiveStatus | None:
    """A ``refused`` status for the invalid command ``payload`` on the robot key ``key``, when
    it is a msgpack map whose ``seq`` (0 when left out) is an int ≥ 0; else None."""
    robot = keys.robot_of(key)
    if robot is None or len(payload) > MAX_PAYLOAD_BYTES:
        return None
    try:
        decode(payload, PrimitiveCommand)
        return None  # it validates: not ours to answer here
    except DecodeError as exc:
        problem = str(exc)
    try:
        raw = msgpack.unpackb(payload, raw=False, strict_map_key=True)
    except (ValueError, msgpack.UnpackException, TypeError):
        return None
    if not isinstance(raw, dict):
        return None
    seq = raw.get("seq", 0)
    if type(seq) is not int or seq < 0:
        return None
    primitive = raw.get("primitive")
    return PrimitiveStatus(
        robot=robot,
        command_seq=seq,
        primitive=primitive[:MAX_ECHO] if isinstance(primitive, str) else "",
        state="refused",
        reason=problem,
    )
