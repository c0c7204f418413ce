"""A pydantic field type for numpy arrays that travel as dtype + shape + raw bytes.

On the wire an array is the msgpack map ``{"dtype": "<u1", "shape": [120, 160, 3],
"data": <bin>}``; decoding wraps the received bytes with ``np.frombuffer`` (zero-copy, so the
array is read-only). The byte count must match the shape, or validation fails.

A field declares what its array must be with :class:`Array`: its dimensions (fixed sizes, or
names such as ``"N"`` that the model's :func:`check_named_dims` ties across fields), its dtypes,
and whether NaN may mark a missing value; anything else is refused at decode, so a wrong array
never reaches a brain (contract 3).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Annotated, Any

import numpy as np
from pydantic import BaseModel, GetJsonSchemaHandler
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


#: A dimension: a fixed size, a name tying it to same-named dimensions of the model's other
#: arrays, or None for any size.
Dim = int | str | None

FLOAT_DTYPES: tuple[str, ...] = ("<f4", "<f8")


@dataclass(frozen=True)
class Array:
    """What an array field must hold: ``Annotated[np.ndarray, Array(("N", 2))]`` is N×2 finite
    floats. ``allow_nan`` lets NaN mark a missing value, ``allow_inf`` lets infinities through
    (arrays a learner reads refuse both); ``may_be_empty`` also takes a 0-length vector (a value
    not measured). Pydantic validates the field from an ndarray or a wire map against it and
    exports it in the field's JSON Schema.
    """

    shape: tuple[Dim, ...] | None = None
    dtypes: tuple[str, ...] = FLOAT_DTYPES
    allow_nan: bool = False
    allow_inf: bool = False
    may_be_empty: bool = False

    def describe(self) -> str:
        """What the array must be, in words, e.g. ``needs N×2 of <f4 or <f8, finite``."""
        dims = (
            "any shape"
            if self.shape is None
            else "×".join("any" if d is None else str(d) for d in self.shape)
        )
        allowed = [word for word, ok in (("NaN", self.allow_nan), ("±inf", self.allow_inf)) if ok]
        finite = f", finite or {' or '.join(allowed)}" if allowed else ", finite"
        empty = " (or empty)" if self.may_be_empty else ""
        return f"needs {dims}{empty} of {' or '.join(self.dtypes)}{finite}"

    def validate(self, value: Any) -> np.ndarray:
        array = array_from_wire(value)
        if array.dtype.str not in self.dtypes:
            raise ValueError(f"array dtype {array.dtype.str} is not {' or '.join(self.dtypes)}")
        if self.may_be_empty and array.shape == (0,):
            return array
        if self.shape is not None and (
            array.ndim != len(self.shape)
            or any(type(d) is int and n != d for n, d in zip(array.shape, self.shape, strict=True))
        ):
            raise ValueError(f"array of shape {array.shape}: {self.describe()}")
        if array.dtype.kind == "f" and not (self.allow_nan and self.allow_inf):
            bad = np.zeros(array.shape, dtype=bool)
            if not self.allow_nan:
                bad |= np.isnan(array)
            if not self.allow_inf:
                bad |= np.isinf(array)
            if bad.any():
                raise ValueError(f"array holds {int(bad.sum())} refused values: {self.describe()}")
        return array

    def __get_pydantic_core_schema__(self, source: Any, handler: Any) -> core_schema.CoreSchema:
        return core_schema.no_info_plain_validator_function(
            self.validate,
            serialization=core_schema.plain_serializer_function_ser_schema(
                array_to_wire, when_used="json-unless-none"
            ),
        )

    def __get_pydantic_json_schema__(
        self, schema: core_schema.CoreSchema, handler: GetJsonSchemaHandler
    ) -> JsonSchemaValue:
        shape: dict[str, Any] = {"type": "array", "items": {"type": "integer", "minimum": 0}}
        if self.shape is not None:
            shape["minItems"] = shape["maxItems"] = len(self.shape)
        return {
            "type": "object",
            "title": "NDArray",
            "description": "numpy array: dtype (numpy type string), shape, data (raw bytes, "
            f"C order, msgpack bin); {self.describe()}",
            "properties": {
                "dtype": {"type": "string", "enum": list(self.dtypes)},
                "shape": shape,
                "data": {"type": "string", "contentEncoding": "binary"},
            },
            "required": ["dtype", "shape", "data"],
            "additionalProperties": False,
        }


NDArray = Annotated[np.ndarray, Array(dtypes=WIRE_DTYPES, allow_nan=True, allow_inf=True)]
"""An array of any shape and wire dtype."""


def check_named_dims(model: BaseModel) -> None:
    """Refuse ``model`` unless every named dimension has one size across its array fields
    (an empty ``may_be_empty`` vector binds nothing)."""
    sizes: dict[str, tuple[int, str]] = {}
    for name, field in type(model).model_fields.items():
        spec = next((m for m in field.metadata if isinstance(m, Array)), None)
        array = getattr(model, name)
        if spec is None or spec.shape is None or (spec.may_be_empty and array.shape == (0,)):
            continue
        for dim, size in zip(spec.shape, array.shape, strict=True):
            if not isinstance(dim, str):
                continue
            seen = sizes.setdefault(dim, (size, name))
            if seen[0] != size:
                raise ValueError(f"{name} has {dim}={size} but {seen[1]} has {dim}={seen[0]}")
