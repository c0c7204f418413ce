"""The kicked ball's trace keeps the ball's own motion and drops the robot's."""

from __future__ import annotations

import numpy as np
import pytest

from schemas.cues import Blob, VisionCues
from services.perception.kick_trace import KickTrace

CENTERS = np.zeros((4, 2))


def _cues(
    center: tuple[float, float],
    flow: tuple[float, float] | None,
    own: tuple[float, float] | None,
    stamp_s: float = 0.0,
) -> VisionCues:
    ball = Blob(
        label="ball",
        center_px=center,
        area_px=30.0,
        bbox_px=(0, 0, 1, 1),
        flow_px=flow,
        compensated_flow_px=own,
    )
    zero = np.zeros((4, 2))
    return VisionCues(
        robot="hoap1",
        stamp_s=stamp_s,
        frame_index=1,
        command_seq=1,
        blobs=[ball],
        flow_centers_px=CENTERS,
        flow_px=zero,
        compensated_flow_px=zero,
        latency_s=0.0,
    )


def test_a_still_ball_seen_from_a_swinging_head_has_a_still_trace() -> None:
    """The head's motion moves the ball's image; with it taken out the trace stays put."""
    trace = KickTrace()
    trace.add(_cues((80.0, 100.0), None, None))
    for k in range(1, 6):
        sway = 3.0 * np.sin(k)
        trace.add(_cues((80.0 + sway, 100.0 - k), (1.0, -1.0), (0.0, 0.0)))
    assert np.allclose(trace.points_px, [80.0, 100.0])
    assert np.ptp(trace.seen_px, axis=0).max() > 3.0


def test_the_trace_crosses_the_pole_row_where_the_ball_went() -> None:
    """Interpolated between frames either side, extrapolated when the ball left view first."""
    trace = KickTrace()
    trace.add(_cues((80.0, 100.0), None, None))
    for _ in range(4):
        trace.add(_cues((0.0, 0.0), (2.0, -10.0), (2.0, -10.0)))
    crossing = trace.crossing(75.0)
    assert crossing is not None and np.allclose(crossing, [85.0, 75.0])
    far = trace.crossing(40.0)
    assert far is not None and np.allclose(far, [92.0, 40.0])
    assert trace.crossing(120.0) is None


def test_the_trace_times_the_roll_from_the_ball_s_start_to_a_row() -> None:
    """Still for 0.3 s, then 10 px up the image every 0.1 s: row 75 is 2.5 frames after the
    last still frame; a row never reached gives the time watched rolling; a still ball none."""
    trace = KickTrace()
    for k in range(4):
        trace.add(_cues((80.0, 100.0), (0.0, 0.0), (0.0, 0.0), 0.1 * k))
    for k in range(4, 8):
        trace.add(_cues((0.0, 0.0), (0.0, -10.0), (0.0, -10.0), 0.1 * k))
    assert trace.rolling_s(75.0) == pytest.approx(0.25)
    assert trace.rolling_s(20.0) == pytest.approx(0.4)
    still = KickTrace()
    for k in range(3):
        still.add(_cues((80.0, 100.0), (0.0, 0.0), (0.0, 0.0), 0.1 * k))
    assert still.rolling_s(75.0) is None
