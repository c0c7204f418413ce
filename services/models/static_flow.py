"""A humanoid's static-scene flow per primitive (the paper's self-motion compensation), as the
store keeps it: an npz of one N×2 array per primitive."""

from __future__ import annotations

import io

import numpy as np


def static_flow_bytes(flows: dict[str, np.ndarray]) -> bytes:
    """The static flows as an npz: one N×2 array per primitive."""
    buffer = io.BytesIO()
    np.savez(buffer, **flows)  # type: ignore[arg-type]
    return buffer.getvalue()


def static_flow_from_bytes(payload: bytes) -> dict[str, np.ndarray]:
    """The static flows :func:`static_flow_bytes` wrote; ValueError unless each is N×2 over
    the same N windows."""
    with np.load(io.BytesIO(payload), allow_pickle=False) as data:
        flows = {name: data[name] for name in data.files}
    shapes = {flow.shape for flow in flows.values()}
    if len(shapes) > 1 or any(len(shape) != 2 or shape[1] != 2 for shape in shapes):
        found = ", ".join(f"{name} {flow.shape}" for name, flow in flows.items())
        raise ValueError(f"static flows must be N×2 over the same N windows: {found}")
    return flows
