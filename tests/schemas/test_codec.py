"""The codec round-trips every model and every wire dtype, and refuses broken payloads."""

from __future__ import annotations

import msgpack
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp
from pydantic import BaseModel

from schemas.base import Message
from schemas.codec import DecodeError, decode, encode
from schemas.cues import VisionCues
from schemas.ndarray import WIRE_DTYPES, NDArray
from schemas.sensors import CameraImage, Proprioception
from schemas.topics import all_models
from tests.schemas.examples import broken_image_payloads, example


def assert_same(a: object, b: object) -> None:
    """Deep equality that treats arrays by value (NaN equal to NaN)."""
    if isinstance(a, BaseModel):
        assert type(a) is type(b)
        for name in type(a).model_fields:
            assert_same(getattr(a, name), getattr(b, name))
    elif isinstance(a, np.ndarray):
        assert isinstance(b, np.ndarray) and a.dtype == b.dtype and a.shape == b.shape
        assert np.array_equal(a, b, equal_nan=a.dtype.kind == "f")
    elif isinstance(a, list | tuple):
        assert len(a) == len(b)  # type: ignore[arg-type]
        for x, y in zip(a, b, strict=True):  # type: ignore[call-overload]
            assert_same(x, y)
    elif isinstance(a, dict):
        assert a.keys() == b.keys()  # type: ignore[attr-defined]
        for k in a:
            assert_same(a[k], b[k])  # type: ignore[index]
    else:
        assert a == b


@settings(max_examples=60, deadline=None)
@given(
    model=st.sampled_from(all_models()),
    seed=st.integers(0, 2**32 - 1),
    seq=st.integers(0, 2**62),
    stamp_s=st.floats(0, 1e9, allow_nan=False),
)
def test_every_model_round_trips(model, seed, seq, stamp_s) -> None:
    message = example(model, np.random.default_rng(seed)).model_copy(
        update={"seq": seq, "stamp_s": stamp_s}
    )
    assert_same(decode(encode(message), model), message)


class _AnyArray(Message):
    """A message whose array may have any shape and wire dtype."""

    array: NDArray


@settings(max_examples=80, deadline=None)
@given(
    array=hnp.arrays(
        dtype=st.sampled_from([np.dtype(d) for d in WIRE_DTYPES]),
        shape=hnp.array_shapes(min_dims=1, max_dims=3, min_side=0, max_side=6),
    )
)
def test_arrays_of_every_wire_dtype_round_trip(array: np.ndarray) -> None:
    back = decode(encode(_AnyArray(array=array)), _AnyArray)
    assert_same(back.array, array)


def test_decode_is_zero_copy_and_read_only() -> None:
    image = example(CameraImage, np.random.default_rng(1))
    back = decode(encode(image), CameraImage)
    assert not back.image.flags.writeable
    assert not back.image.flags.owndata


def _wire(message: Message) -> dict:
    return msgpack.unpackb(encode(message), raw=False)


@pytest.mark.parametrize("case", list(broken_image_payloads()))
def test_broken_payloads_raise_decode_error(case: str) -> None:
    with pytest.raises(DecodeError):
        decode(broken_image_payloads()[case], CameraImage)


@pytest.mark.parametrize("value", [float("nan"), float("inf"), -float("inf")])
def test_non_finite_scalars_are_refused(value: float) -> None:
    wire = _wire(example(VisionCues, np.random.default_rng(4)))
    wire["latency_s"] = value
    with pytest.raises(DecodeError, match="latency_s"):
        decode(msgpack.packb(wire), VisionCues)


def test_wrong_schema_version_is_refused() -> None:
    wire = _wire(example(CameraImage, np.random.default_rng(5)))
    wire["schema_version"] = 99
    with pytest.raises(DecodeError, match="schema_version"):
        decode(msgpack.packb(wire), CameraImage)


def _cues_with(**arrays: np.ndarray) -> dict:
    wire = _wire(example(VisionCues, np.random.default_rng(6)))
    return dict(wire, **{name: _wire_array(a) for name, a in arrays.items()})


def _wire_array(array: np.ndarray) -> dict:
    return {"dtype": array.dtype.str, "shape": list(array.shape), "data": array.tobytes()}


_N = 24  # windows in the example cues


@pytest.mark.parametrize(
    ("wire", "reason"),
    [
        (_cues_with(flow_px=np.zeros((2, _N))), "flow_px: .*shape \\(2, 24\\): needs N×2"),
        (_cues_with(compensated_flow_px=np.zeros((_N - 1, 2))), "N=23 but flow_centers_px"),
        (_cues_with(flow_texture_px=np.ones(_N + 1)), "flow_texture_px has N=25"),
        (_cues_with(flow_centers_px=np.full((_N, 2), np.nan)), "flow_centers_px: .*refused"),
        (_cues_with(flow_px=np.full((_N, 2), np.inf)), "flow_px: .*refused"),
        (_cues_with(flow_px=np.zeros((_N, 2), np.int32)), "flow_px: .*dtype <i4"),
    ],
    ids=["transposed", "fewer rows", "texture", "NaN centres", "inf flow", "int flow"],
)
def test_cues_arrays_must_agree_in_shape_and_be_finite(wire: dict, reason: str) -> None:
    with pytest.raises(DecodeError, match=reason):
        decode(msgpack.packb(wire), VisionCues)


def test_cues_may_leave_texture_unmeasured_and_flow_ambiguous() -> None:
    flow = np.full((_N, 2), np.nan)
    wire = _cues_with(flow_px=flow, compensated_flow_px=flow, flow_texture_px=np.zeros(0))
    assert decode(msgpack.packb(wire), VisionCues).flow_texture_px.shape == (0,)


@pytest.mark.parametrize(
    ("field", "array", "reason"),
    [
        ("joint_velocities_rad_s", np.zeros(22), "J=22 but joint_angles_rad has J=23"),
        ("cop_in_foot_m", np.zeros((1, 2)), "F=1 but foot_forces_n has F=2"),
        ("foot_forces_n", np.zeros((2, 3)), "foot_forces_n: .*needs F×4"),
        ("joint_angles_rad", np.full(23, np.nan), "joint_angles_rad: .*refused"),
    ],
)
def test_proprioception_arrays_agree(field: str, array: np.ndarray, reason: str) -> None:
    wire = _wire(example(Proprioception, np.random.default_rng(7)))
    wire[field] = _wire_array(array)
    with pytest.raises(DecodeError, match=reason):
        decode(msgpack.packb(wire), Proprioception)


def test_a_body_with_no_feet_and_no_joints_is_valid() -> None:
    wire = _wire(example(Proprioception, np.random.default_rng(8)))
    empty = {"joint_angles_rad": (0,), "joint_velocities_rad_s": (0,)}
    for name, shape in {**empty, "foot_forces_n": (0, 4), "cop_in_foot_m": (0, 2)}.items():
        wire[name] = _wire_array(np.zeros(shape))
    assert decode(msgpack.packb(wire), Proprioception).foot_forces_n.shape == (0, 4)


def test_array_shapes_are_in_the_json_schema() -> None:
    flow = VisionCues.model_json_schema()["properties"]["flow_px"]
    assert flow["properties"]["shape"]["maxItems"] == 2
    assert flow["properties"]["dtype"]["enum"] == ["<f4", "<f8"]
    image = CameraImage.model_json_schema()["properties"]["image"]
    assert image["properties"]["dtype"]["enum"] == ["|u1"]
