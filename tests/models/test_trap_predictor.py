"""The trap predictor and decision on synthetic rolls seen through a pinhole camera."""

from __future__ import annotations

import io
import math
from dataclasses import dataclass

import numpy as np
import pytest
import torch

from schemas.cues import Blob, VisionCues
from services.models.trap_predictor import (
    LEFT,
    RIGHT,
    BallSighting,
    Prediction,
    ReachCalibration,
    TrapDecision,
    TrapObservation,
    TrapPredictor,
    TrapSample,
    roll_samples,
    train_predictor,
)
from services.perception.rolling import row_crossing

torch.set_num_threads(1)  # like the services: two cores shared by many processes

SIZE = (160.0, 120.0)
FRAME_S = 0.1
NOISE_PX = 0.3


@dataclass(frozen=True)
class Camera:
    """A pinhole camera ``height_m`` above the floor point (0, 0), looking ahead (+x) and
    ``pitch_rad`` down; +y is the robot's left, image u grows to its right."""

    height_m: float = 0.40
    pitch_rad: float = 0.8
    fov_deg: float = 100.0
    ball_radius_m: float = 0.03

    @property
    def focal_px(self) -> float:
        return SIZE[0] / 2.0 / math.tan(math.radians(self.fov_deg) / 2.0)

    def project(self, floor_m: np.ndarray) -> np.ndarray:
        """(N, 2) image centres of a ball resting on floor points (N, 2) (ahead, left)."""
        x, y = np.asarray(floor_m, dtype=np.float64).reshape(-1, 2).T
        h, c, s = (
            self.height_m - self.ball_radius_m,
            math.cos(self.pitch_rad),
            math.sin(self.pitch_rad),
        )
        depth = x * c + h * s
        down = h * c - x * s
        return np.column_stack(
            [
                SIZE[0] / 2.0 - self.focal_px * y / depth,
                SIZE[1] / 2.0 + self.focal_px * down / depth,
            ]
        )


CAMERA = Camera()
ARRIVAL_X_M = 0.10
"""The trap line: balls are stopped this far ahead of the floor point under the camera."""
ARRIVAL_ROW_PX = float(CAMERA.project(np.array([[ARRIVAL_X_M, 0.0]]))[0, 1])


@dataclass(frozen=True)
class Roll:
    """A ball decelerating at a constant rate along a straight line on the floor."""

    start_m: np.ndarray
    heading: np.ndarray
    speed_m_s: float
    decel_m_s2: float

    def at(self, t_s: np.ndarray) -> np.ndarray:
        t = np.minimum(t_s, self.speed_m_s / self.decel_m_s2)  # at rest once stopped
        travelled = self.speed_m_s * t - 0.5 * self.decel_m_s2 * t**2
        return self.start_m + travelled[:, None] * self.heading

    def arrival(self) -> tuple[float, float] | None:
        """Exact time and image u at the trap line, None if the ball stops short."""
        along = (self.start_m[0] - ARRIVAL_X_M) / -self.heading[0]
        disc = self.speed_m_s**2 - 2.0 * self.decel_m_s2 * along
        if along <= 0.0 or disc <= 0.0:
            return None
        t = (self.speed_m_s - math.sqrt(disc)) / self.decel_m_s2
        return t, float(CAMERA.project(self.at(np.array([t])))[0, 0])


def random_rolls(count: int, seed: int) -> list[tuple[Roll, np.ndarray, np.ndarray]]:
    """Rolls from 0.4–1.5 m ahead towards a point −0.35…0.35 m beside the body on the trap line,
    at 0.3–1.0 m/s slowing by 0.3–0.6 m/s²; kept when the ball arrives and stays in view. Each
    with its frames' times and noisy image centres, up to a little past the arrival."""
    rng = np.random.default_rng(seed)
    found: list[tuple[Roll, np.ndarray, np.ndarray]] = []
    while len(found) < count:
        start = np.array([rng.uniform(0.4, 1.5) + ARRIVAL_X_M, rng.uniform(-0.5, 0.5)])
        aim = np.array([ARRIVAL_X_M, rng.uniform(-0.35, 0.35)])
        heading = (aim - start) / np.linalg.norm(aim - start)
        roll = Roll(start, heading, rng.uniform(0.3, 1.0), rng.uniform(0.3, 0.6))
        arrival = roll.arrival()
        if arrival is None:
            continue
        times = np.arange(0.0, arrival[0] + 2 * FRAME_S, FRAME_S)
        centres = CAMERA.project(roll.at(times)) + rng.normal(0.0, NOISE_PX, (len(times), 2))
        if (centres < 0.0).any() or (centres[:, 0] > SIZE[0]).any():
            continue
        found.append((roll, times, centres))
    return found


@pytest.fixture(scope="module")
def trained() -> TrapPredictor:
    samples = []
    for i, (_, times, centres) in enumerate(random_rolls(240, seed=0)):
        samples += roll_samples(times, centres, ARRIVAL_ROW_PX, roll=i)
    return train_predictor(samples, SIZE, seed=0, steps=1500, held_out=0.2)


def test_held_out_rolls_arrive_where_and_when_predicted(trained: TrapPredictor) -> None:
    """Every 0.3 s of 60 rolls never trained on, against their exact arrival (Fig. 13)."""
    u_errors, t_errors, near = [], [], []
    for roll, times, centres in random_rolls(60, seed=1):
        truth = roll.arrival()
        assert truth is not None
        samples = roll_samples(times, centres, ARRIVAL_ROW_PX, every_s=0.3)
        seen = row_crossing(times, centres, ARRIVAL_ROW_PX)
        assert seen is not None
        at = seen[0] - np.array([s.time_left_s for s in samples])  # the observations' times
        predicted = trained.predict_many([s.observation for s in samples])
        t_errors += list(np.abs(predicted[:, 1] - (truth[0] - at)))
        near += list(truth[0] - at < 0.5)
        u_errors += list(np.abs(predicted[:, 0] - truth[1]))
    assert len(t_errors) > 150
    assert np.median(t_errors) < 0.1, np.median(t_errors)
    assert np.median(u_errors) < 3.0, np.median(u_errors)
    assert np.median(np.array(t_errors)[near]) < 0.05  # sharper as the ball comes (Fig. 13)
    assert trained.metrics["held_out_time_err_s"] < 0.2
    print(
        f"held-out: time median {np.median(t_errors):.3f} s,"
        f" 90% {np.quantile(t_errors, 0.9):.3f} s;"
        f" arrival u median {np.median(u_errors):.2f} px, 90% {np.quantile(u_errors, 0.9):.2f} px;"
        f" {len(t_errors)} predictions; metrics {trained.metrics}"
    )


FOOT_Y_M = 0.045
MAX_REACH_M = 0.05


def foot_u_px(y_m: float) -> float:
    return float(CAMERA.project(np.array([[ARRIVAL_X_M, y_m]]))[0, 0])


def calibration() -> ReachCalibration:
    """The feet's image u at the trap line over trap runs of three reaches each; a ball is
    stopped up to 5 cm beside a foot (half a foot plus the ball's radius)."""
    reaches = np.array([0.0, 0.025, 0.05])
    left = (reaches, np.array([foot_u_px(FOOT_Y_M + r) for r in reaches]))
    right = (reaches, np.array([foot_u_px(-FOOT_Y_M - r) for r in reaches]))
    catch_px = foot_u_px(0.0) - foot_u_px(0.05)
    return ReachCalibration.from_trials(left, right, MAX_REACH_M, catch_px)


def test_the_foot_on_the_balls_side_goes_out_as_far_as_it_must_and_no_farther() -> None:
    decide = TrapDecision(calibration(), lead_s=0.5).choose
    for y_m, primitive, reach_m in (
        (0.08, LEFT, 0.035),
        (-0.08, RIGHT, 0.035),
        (0.01, LEFT, 0.0),  # between the feet: the nearer foot, not moved out
        (-0.13, RIGHT, MAX_REACH_M),  # beyond the reach but within the catch
    ):
        choice = decide(Prediction(foot_u_px(y_m), 2.0))
        assert choice is not None and choice.primitive == primitive, (y_m, choice)
        assert choice.reach_m == pytest.approx(reach_m, abs=1e-6)
    for y_m in (0.16, -0.16, 0.4):  # beyond reach and catch: unreachable, no trap
        assert decide(Prediction(foot_u_px(y_m), 0.3)) is None


def test_the_trap_starts_when_the_ball_is_due_within_the_foot_out_time() -> None:
    now = TrapDecision(calibration(), lead_s=0.5)
    assert [now.start_now(Prediction(80.0, t)) for t in (0.9, 0.6, 0.5, 0.2, -0.1)] == [
        False,
        False,
        True,
        True,
        True,
    ]
    sampled = TrapDecision(calibration(), lead_s=0.5, period_s=0.3)  # next look in 0.3 s
    assert [sampled.start_now(Prediction(80.0, t)) for t in (0.9, 0.8, 0.7)] == [False, True, True]
    choice = sampled.choose(Prediction(foot_u_px(0.06), 0.75))
    assert choice is not None and choice.start_now


def test_held_out_rolls_are_stopped_or_let_go_when_out_of_reach(trained: TrapPredictor) -> None:
    """A prediction every 0.3 s until one says start; the foot then chosen must stop the ball
    (its image within the catch of the true arrival), and balls beyond it get no trap."""
    reach = calibration()
    decision = TrapDecision(reach, lead_s=0.5, period_s=0.3)
    right = unreachable = rolls = 0
    starts = []
    for roll, times, centres in random_rolls(60, seed=1):
        truth = roll.arrival()
        assert truth is not None
        out_of_reach = decision.choose(Prediction(truth[1], 0.0)) is None
        unreachable += out_of_reach
        samples = roll_samples(times, centres, ARRIVAL_ROW_PX, every_s=0.3)
        for sample in samples:
            prediction = trained.predict(sample.observation)
            if decision.start_now(prediction):
                break
        choice = decision.choose(prediction)
        rolls += 1
        if choice is None:
            right += out_of_reach
            continue
        right += abs(reach.foot_u_px(choice.primitive, choice.reach_m) - truth[1]) <= reach.catch_px
        seen = row_crossing(times, centres, ARRIVAL_ROW_PX)
        assert seen is not None
        starts.append(truth[0] - (seen[0] - sample.time_left_s))  # true time left at the start
    assert 0 < unreachable < rolls
    assert right >= 0.95 * rolls, (right, rolls)
    assert np.quantile(starts, 0.1) > 0.4 and np.quantile(starts, 0.9) < 0.9, starts
    print(
        f"{right}/{rolls} stopped or rightly let go, {unreachable} out of reach, "
        f"start {np.quantile(starts, 0.1):.2f}–{np.quantile(starts, 0.9):.2f} s before arrival"
    )


def test_a_ball_that_stops_short_or_is_seen_once_gives_no_samples() -> None:
    times = np.arange(0.0, 1.0, FRAME_S)
    short = np.column_stack([np.full(len(times), 80.0), np.linspace(40.0, 60.0, len(times))])
    assert roll_samples(times, short, ARRIVAL_ROW_PX) == []
    assert roll_samples(times[:1], short[:1], ARRIVAL_ROW_PX) == []
    came = np.column_stack([np.linspace(60.0, 80.0, 11), np.linspace(50.0, 110.0, 11)])
    crossing = row_crossing(np.arange(11) * FRAME_S, came, 98.0)
    assert crossing is not None
    assert crossing == pytest.approx((0.8, 76.0))
    samples = roll_samples(np.arange(11) * FRAME_S, came, 98.0)
    assert [round(s.time_left_s, 6) for s in samples] == [0.5, 0.4, 0.3, 0.2, 0.1]
    assert samples[0].observation.before.v_px == pytest.approx(50.0)  # the frame 0.3 s earlier
    assert samples[0].observation.now.dv_px_s == pytest.approx(60.0)


def small_samples() -> list[TrapSample]:
    samples = []
    for i, (_, times, centres) in enumerate(random_rolls(20, seed=3)):
        samples += roll_samples(times, centres, ARRIVAL_ROW_PX, roll=i)
    return samples


def test_training_is_deterministic_given_a_seed() -> None:
    samples = small_samples()
    a, b = (train_predictor(samples, SIZE, seed=5, steps=50) for _ in range(2))
    assert a.to_bytes() == b.to_bytes()


def test_bytes_round_trip_keeps_the_predictions_and_the_calibration() -> None:
    samples = small_samples()
    predictor = train_predictor(samples, SIZE, seed=0, steps=50)
    predictor.reach = calibration()
    loaded = TrapPredictor.from_bytes(predictor.to_bytes())
    observations: list[TrapObservation] = [s.observation for s in samples]
    np.testing.assert_array_equal(
        loaded.predict_many(observations), predictor.predict_many(observations)
    )
    assert loaded.reach == predictor.reach
    assert loaded.metrics == predictor.metrics
    assert loaded.image_size_px == SIZE and loaded.time_scale_s == predictor.time_scale_s


def test_corrupt_payloads_raise_value_error() -> None:
    payload = train_predictor(small_samples(), SIZE, seed=0, steps=5).to_bytes()
    for bad in (b"", b"not a trap predictor", payload[: len(payload) // 2]):
        with pytest.raises(ValueError, match="trap predictor"):
            TrapPredictor.from_bytes(bad)
    buffer = io.BytesIO()
    state = torch.load(io.BytesIO(payload), weights_only=True)
    state["hidden"] = 8  # the weights are of 32 hidden units
    torch.save(state, buffer)
    with pytest.raises(ValueError, match="net"):
        TrapPredictor.from_bytes(buffer.getvalue())
    del state["lag_s"]
    buffer = io.BytesIO()
    torch.save(state, buffer)
    with pytest.raises(ValueError, match="missing"):
        TrapPredictor.from_bytes(buffer.getvalue())


def test_a_sighting_is_the_ball_blobs_centre_and_its_flow_per_second() -> None:
    def cues(flow_px: tuple[float, float] | None) -> VisionCues:
        ball = Blob(label="ball", center_px=(70.0, 50.0), area_px=20.0, bbox_px=(68, 48, 4, 4))
        return VisionCues(
            robot="hoap1",
            frame_index=3,
            command_seq=1,
            blobs=[ball.model_copy(update={"flow_px": flow_px})],
            flow_centers_px=np.zeros((0, 2)),
            flow_px=np.zeros((0, 2)),
            compensated_flow_px=np.zeros((0, 2)),
            latency_s=0.0,
        )

    assert BallSighting.from_cues(cues((1.0, 4.0)), FRAME_S) == BallSighting(70.0, 50.0, 10.0, 40.0)
    assert BallSighting.from_cues(cues(None), FRAME_S) is None
