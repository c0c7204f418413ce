"""A pydantic field type for numpy arrays that travel as dtype + shape + raw bytes.

On the wire an array is the msgpack map ``{"dtype": "<u1", "shape": [120, 160, 3],
"data": <bin>}``; decoding wraps the received bytes with ``np.frombuffer`` (zero-copy, so the
array is read-only). The byte count must match the shape, or validation fails.
"""

from __future__ import annotations

import math
from typing import Annotated, Any

import numpy as np
from pydantic import GetJsonSchemaHandler
from pydantic.json_schema import JsonSchemaValue
from pydantic_core import core_schema

#: dtypes allowed on the bus (little-endian), so a foreign client knows what it may meet.
WIRE_DTYPES: tuple[str, ...] = ("|b1", "|u1", "<u2", "<i2", "<i4", "<i8", "<f4", "<f8")

#: Upper bound on one array's size; larger payloads are refused, not allocated.
MAX_ARRAY_BYTES = 32 * 1024 * 1024


def array_to_wire(array: np.ndarray) -> dict[str, Any]:
    """Return the wire map of ``array`` (a copy only when it is not C-contiguous little-endian)."""
    if not array.flags.c_contiguous or array.dtype.byteorder == ">":
        array = np.ascontiguousarray(array, dtype=array.dtype.newbyteorder("<"))
    return {"dtype": array.dtype.str, "shape": list(array.shape), "data": array.data}


_ITEMSIZE = {d: np.dtype(d).itemsize for d in WIRE_DTYPES}


def array_from_wire(value: Any) -> np.ndarray:
    """Build an array from its wire map, checking dtype, shape and byte count (no copy)."""
    if isinstance(value, np.ndarray):
        if value.dtype.str not in _ITEMSIZE:
            raise ValueError(f"array dtype {value.dtype.str} is not one of {WIRE_DTYPES}")
        return value
    if not isinstance(value, dict) or len(value) != 3:
        raise ValueError("an array must be a map with exactly dtype, shape and data")
    try:
        dtype, shape, data = value["dtype"], value["shape"], value["data"]
    except KeyError as exc:
        raise ValueError(f"an array map lacks {exc}") from None
    itemsize = _ITEMSIZE.get(dtype) if isinstance(dtype, str) else None
    if itemsize is None:
        raise ValueError(f"array dtype {dtype!r} is not one of {WIRE_DTYPES}")
    if not isinstance(shape, list | tuple) or not all(type(n) is int and n >= 0 for n in shape):
        raise ValueError(f"array shape {shape!r} must be a list of non-negative integers")
    if not isinstance(data, bytes | bytearray | memoryview):
        raise ValueError("array data must be raw bytes")
    expected = math.prod(shape) * itemsize
    if expected > MAX_ARRAY_BYTES:
        raise ValueError(f"array of {expected} bytes exceeds the {MAX_ARRAY_BYTES} byte limit")
    if len(data) != expected:
        raise ValueError(f"array data has {len(data)} bytes, shape {shape} needs {expected}")
    return np.frombuffer(data, dtype=dtype).reshape(shape)


class _NDArrayAnnotation:
    """Pydantic hooks: validate from an ndarray or a wire map, export a JSON Schema."""

    @classmethod
    def __get_pydantic_core_schema__(cls, source: Any, handler: Any) -> core_schema.CoreSchema:
        return core_schema.no_info_plain_validator_function(
            array_from_wire,
            serialization=core_schema.plain_serializer_function_ser_schema(
                array_to_wire, when_used="json-unless-none"
            ),
        )

    @classmethod
    def __get_pydantic_json_schema__(
        cls, schema: core_schema.CoreSchema, handler: GetJsonSchemaHandler
    ) -> JsonSchemaValue:
        return {
            "type": "object",
            "title": "NDArray",
            "description": "numpy array: dtype (numpy type string), shape, data (raw bytes, "
            "C order, msgpack bin)",
            "properties": {
                "dtype": {"type": "string", "enum": list(WIRE_DTYPES)},
                "shape": {"type": "array", "items": {"type": "integer", "minimum": 0}},
                "data": {"type": "string", "contentEncoding": "binary"},
            },
            "required": ["dtype", "shape", "data"],
            "additionalProperties": False,
        }


NDArray = Annotated[np.ndarray, _NDArrayAnnotation]
