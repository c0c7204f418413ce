"""The kick net learns, kick by kick, which parameters send the ball at a pole in the image, and
how soon."""

from __future__ import annotations

import numpy as np
import pytest

from services.models.kick_net import KickNet, KickSample

SIZE = (160, 120)


def _kicked(ball: np.ndarray, pole: np.ndarray, theta: float) -> np.ndarray:
    """A synthetic monotone kick: the parameter sets the direction, and the ball crosses the
    pole's row at the point that direction reaches."""
    angle = 0.9 * np.tanh(2.0 * (theta - 0.5))
    rise = ball[1] - pole[1]
    return np.array([ball[0] + rise * np.tan(angle), pole[1]])


def _placement(rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    ball = np.array([rng.uniform(70, 90), rng.uniform(95, 105)])
    pole = np.array([rng.uniform(30, 130), rng.uniform(35, 55)])
    return ball, pole


def test_the_net_learns_a_monotone_kick_to_within_two_pixels() -> None:
    """Thirty kicks with exploration, then unseen poles are hit to < 2 px (median)."""
    rng = np.random.default_rng(0)
    net = KickNet(SIZE, ["hip_yaw"])
    first_errors = []
    for trial in range(30):
        ball, pole = _placement(rng)
        theta = float(net.explore(net.params_for(ball, pole, 2.0), rng)[0])
        reached = _kicked(ball, pole, theta)
        if trial < 3:
            first_errors.append(abs(reached[0] - pole[0]))
        net.learn(KickSample(tuple(ball), tuple(reached), (theta,), 2.0))
    errors = []
    for _ in range(20):
        ball, pole = _placement(rng)
        theta = float(net.params_for(ball, pole, 2.0)[0])
        errors.append(abs(_kicked(ball, pole, theta)[0] - pole[0]))
    assert float(np.median(errors)) < 2.0, errors
    assert float(np.median(errors)) < float(np.median(first_errors))


def test_an_untrained_net_kicks_straight_and_survives_its_bytes() -> None:
    """The middle of the range before any kick; a stored net answers as the one it was."""
    net = KickNet(SIZE, ["hip_yaw"])
    assert net.params_for(np.array([80, 100]), np.array([40, 40]), 2.0).tolist() == [0.5]
    again = KickNet.from_bytes(net.to_bytes())
    assert again.net is None and again.samples == []
    for k in range(3):
        net.learn(KickSample((80.0, 100.0), (40.0 + 30 * k, 45.0), (0.2 + 0.3 * k,), 1.0 + k))
    loaded = KickNet.from_bytes(net.to_bytes())
    query = (np.array([80, 100]), np.array([70, 45]), 1.5)
    assert np.allclose(loaded.params_for(*query), net.params_for(*query))
    assert loaded.samples == net.samples and loaded.metrics == net.metrics


def test_a_corrupt_or_mismatched_kick_net_is_refused() -> None:
    """Bad bytes raise ValueError; a sample with the wrong parameter count is refused."""
    with pytest.raises(ValueError, match="not a kick net"):
        KickNet.from_bytes(b"not torch")
    with pytest.raises(ValueError, match="parameters"):
        KickNet(SIZE, ["hip_yaw"]).learn(KickSample((1.0, 2.0), (3.0, 4.0), (0.1, 0.2), 1.0))


def _rolling_s(ball: np.ndarray, pole: np.ndarray, swing: float) -> float:
    """A synthetic pace: the ball climbs the image at 20–80 px/s as the swing goes 0 → 1."""
    return float((ball[1] - pole[1]) / (20.0 + 60.0 * swing))


def test_the_net_learns_how_soon_the_swing_gets_the_ball_there() -> None:
    """Thirty kicks at random swings; then asked for 1–2 s, the kicks take that within 0.15 s
    (median), where the middle swing alone is 0.3–0.9 s off."""
    rng = np.random.default_rng(1)
    net = KickNet(SIZE, ["hip_yaw", "swing"])
    for _ in range(30):
        ball, pole = _placement(rng)
        a = net.explore(net.params_for(ball, pole, 1.5), rng)
        a[1] = rng.uniform()
        reached = _kicked(ball, pole, float(a[0]))
        net.learn(KickSample(tuple(ball), tuple(reached), tuple(a), _rolling_s(ball, pole, a[1])))
    errors, middle = [], []
    for _ in range(20):
        ball, pole = _placement(rng)
        wanted = rng.uniform(1.0, 2.0)
        swing = float(net.params_for(ball, pole, wanted)[1])
        errors.append(abs(_rolling_s(ball, pole, swing) - wanted))
        middle.append(abs(_rolling_s(ball, pole, 0.5) - wanted))
    assert float(np.median(errors)) < 0.15, errors
    assert float(np.median(errors)) < 0.5 * float(np.median(middle))
