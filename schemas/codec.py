"""msgpack codec for bus messages: models as maps, numpy arrays as dtype + shape + raw bytes."""

from __future__ import annotations

from typing import Any, TypeVar

import msgpack
import numpy as np
from pydantic import ValidationError

from schemas.base import Message
from schemas.ndarray import array_to_wire

M = TypeVar("M", bound=Message)

#: Payloads larger than this are refused before unpacking.
MAX_PAYLOAD_BYTES = 40 * 1024 * 1024


class DecodeError(ValueError):
    """A payload that is not a valid message; ``kind`` is a short reason class for counting."""

    def __init__(self, kind: str, detail: str) -> None:
        super().__init__(f"{kind}: {detail}")
        self.kind = kind
        self.detail = detail


def _default(value: Any) -> Any:
    if isinstance(value, np.ndarray):
        return array_to_wire(value)
    if isinstance(value, np.generic):
        return value.item()
    raise TypeError(f"cannot encode {type(value).__name__}")


def encode(message: Message) -> bytes:
    """Serialize a message; arrays go out as raw bytes with no copy beyond msgpack's buffer."""
    return msgpack.packb(message.model_dump(), default=_default, use_bin_type=True)


def decode(payload: bytes | bytearray | memoryview, model: type[M]) -> M:
    """Parse and validate ``payload`` as ``model``; raise DecodeError with a reason class."""
    size = len(payload)
    if size > MAX_PAYLOAD_BYTES:
        raise DecodeError("too_large", f"{size} bytes exceeds {MAX_PAYLOAD_BYTES}")
    try:
        obj = msgpack.unpackb(payload, raw=False, strict_map_key=True)
    except (ValueError, msgpack.UnpackException, TypeError) as exc:
        raise DecodeError("undecodable", f"{type(exc).__name__}: {exc}") from None
    if not isinstance(obj, dict):
        raise DecodeError("not_a_map", f"top level is {type(obj).__name__}")
    try:
        return model.model_validate(obj)
    except ValidationError as exc:
        first = exc.errors()[0]
        where = ".".join([model.__name__, *(str(p) for p in first["loc"])])
        raise DecodeError("invalid", f"{where}: {first['msg']}") from None
