"""A humanoid's static-scene flow per primitive (the paper's self-motion compensation), as the
store keeps it: an npz of one array per primitive.

A walking primitive moves the view the same way frame after frame, so its flow is one N×2
array over the vision's N windows. A kick sways the head out and back, so its flow is F×N×2:
one N×2 per frame of the kick, frame 0 the first frame the kick's command captured.
"""

from __future__ import annotations

import io
import warnings

import numpy as np


def static_flow_bytes(flows: dict[str, np.ndarray]) -> bytes:
    """The static flows as an npz: one N×2 or F×N×2 array per primitive."""
    buffer = io.BytesIO()
    np.savez(buffer, **flows)  # type: ignore[arg-type]
    return buffer.getvalue()


def static_flow_from_bytes(payload: bytes) -> dict[str, np.ndarray]:
    """The static flows :func:`static_flow_bytes` wrote; ValueError unless each is N×2 or
    F×N×2 over the same N windows."""
    with np.load(io.BytesIO(payload), allow_pickle=False) as data:
        flows = {name: data[name] for name in data.files}
    windows = {flow.shape[-2] if flow.ndim in (2, 3) else -1 for flow in flows.values()}
    if len(windows) > 1 or any(
        flow.ndim not in (2, 3) or flow.shape[-1] != 2 for flow in flows.values()
    ):
        found = ", ".join(f"{name} {flow.shape}" for name, flow in flows.items())
        raise ValueError(f"static flows must be N×2 or F×N×2 over the same N windows: {found}")
    return flows


def per_frame_median(runs: list[np.ndarray]) -> np.ndarray:
    """F×N×2 median over runs of one primitive, each Fi×N×2 (frames a run lacks are NaN). A
    window no run matched stays NaN, so the vision leaves it out of the flow at a blob."""
    frames = max(run.shape[0] for run in runs)
    stacked = np.full((len(runs), frames, *runs[0].shape[1:]), np.nan)
    for i, run in enumerate(runs):
        stacked[i, : run.shape[0]] = run
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # a window never matched: NaN
        return np.asarray(np.nanmedian(stacked, axis=0))
