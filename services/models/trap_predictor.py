"""A humanoid's trap (pass paper §3.3, Fig. 13): where and when a rolling ball arrives, which
foot to put out, how far, and when.

Pure core, no I/O. Arrival is what the robot itself sees: the moment the ball's image centre
reaches the arrival row (the image row where its trapping foot stops a ball), and the ball's
image u then. An MLP learns, from the ball's image position and velocity now and ``LAG_S``
earlier (normalised by the image size), the arrival u and the time left; :class:`TrapDecision`
maps a prediction to ``trap_left``/``trap_right`` and a reach through the robot's own reach
calibration, or to None when the ball passes beyond what the body reaches.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import torch
from torch import nn

from schemas.cues import VisionCues
from services.models.nets import fit, mlp, run, state_bytes, state_from_bytes
from services.perception.rolling import frame_at, image_velocity, row_crossing

#: Time between the two sightings the net sees: the paper's prediction period.
LAG_S = 0.3
#: The sighting ``LAG_S`` earlier may be this far from it in time: half a 0.1 s frame period.
LAG_TOLERANCE_S = 0.05
INPUTS = 8
OUTPUTS = 2
HIDDEN = 32
STEPS = 2000
#: Little weight decay: the targets are smooth functions of clean centres, not noisy flows.
WEIGHT_DECAY = 1e-4
LEFT, RIGHT = "trap_left", "trap_right"


@dataclass(frozen=True)
class BallSighting:
    """The ball's image centre and its image velocity at one instant."""

    u_px: float
    v_px: float
    du_px_s: float
    dv_px_s: float

    @classmethod
    def from_cues(cls, cues: VisionCues, frame_s: float) -> BallSighting | None:
        """The ball blob's centre and its own flow over the frame period; None if unseen."""
        blob = cues.blob("ball")
        if blob is None or blob.flow_px is None:
            return None
        (u, v), (du, dv) = blob.center_px, blob.flow_px
        return cls(float(u), float(v), float(du) / frame_s, float(dv) / frame_s)

    def row(self) -> list[float]:
        """(u, v, du, dv) in px and px/s."""
        return [self.u_px, self.v_px, self.du_px_s, self.dv_px_s]


@dataclass(frozen=True)
class TrapObservation:
    """What the net sees: the ball now and ``LAG_S`` earlier."""

    now: BallSighting
    before: BallSighting


@dataclass(frozen=True)
class TrapSample:
    """One observation of a roll and what the robot saw at its arrival."""

    observation: TrapObservation
    arrival_u_px: float
    time_left_s: float
    roll: int = 0


@dataclass(frozen=True)
class Prediction:
    """Where (image u at the arrival row) and in how long the ball arrives."""

    arrival_u_px: float
    time_left_s: float


def roll_samples(
    times_s: np.ndarray,
    centres_px: np.ndarray,
    arrival_row_px: float,
    roll: int = 0,
    every_s: float | None = None,
    lag_s: float = LAG_S,
) -> list[TrapSample]:
    """Samples of one roll from the frames that saw the ball (times and centres), labelled by
    the roll's own crossing of the arrival row: every frame before it with a sighting ``lag_s``
    earlier, or only one each ``every_s`` from the first such; none if the ball never arrived."""
    t = np.asarray(times_s, dtype=np.float64).ravel()
    c = np.asarray(centres_px, dtype=np.float64).reshape(-1, 2)
    crossing = row_crossing(t, c, arrival_row_px)
    if crossing is None:
        return []
    t_arrival, u_arrival = crossing
    velocity = image_velocity(t, c)
    sightings = [BallSighting(*c[i], *velocity[i]) for i in range(len(t))]
    first = t[0] + lag_s - LAG_TOLERANCE_S
    if every_s is None:
        chosen = [i for i in range(len(t)) if t[i] >= first]
    else:
        wanted = np.arange(t[0] + lag_s, t_arrival, every_s)
        chosen = sorted({frame_at(t, w) for w in wanted})
    samples = []
    for i in chosen:
        if t[i] < first or t[i] >= t_arrival or c[i, 1] >= arrival_row_px:
            continue
        j = frame_at(t, t[i] - lag_s)
        if abs(t[j] - (t[i] - lag_s)) > LAG_TOLERANCE_S:
            continue
        observation = TrapObservation(sightings[i], sightings[j])
        samples.append(TrapSample(observation, u_arrival, t_arrival - t[i], roll))
    return samples


@dataclass
class TrapPredictor:
    """The arrival net with the normalisation it was trained in."""

    image_size_px: tuple[float, float]
    time_scale_s: float
    net: nn.Module
    lag_s: float = LAG_S
    metrics: dict[str, float] = field(default_factory=dict)
    reach: ReachCalibration | None = None
    """The robot's own reach calibration, kept with the net so a trapping brain needs one model."""

    # --- normalisation: positions to [-1, 1] of the image, velocities per lag in its half --
    def features(self, observations: list[TrapObservation]) -> np.ndarray:
        """(N, 8) net inputs of the observations."""
        rows = np.array(
            [o.now.row() + o.before.row() for o in observations], dtype=np.float64
        ).reshape(-1, INPUTS)
        size = np.tile(np.asarray(self.image_size_px, dtype=np.float64), 4) / 2.0
        shift = np.tile([1.0, 1.0, 0.0, 0.0], 2)
        scale = np.tile([1.0, 1.0, self.lag_s, self.lag_s], 2)
        return rows * scale / size - shift

    def _targets(self, arrival_u_px: np.ndarray, time_left_s: np.ndarray) -> np.ndarray:
        u = 2.0 * np.asarray(arrival_u_px) / self.image_size_px[0] - 1.0
        return np.column_stack([u, np.asarray(time_left_s) / self.time_scale_s])

    def predict_many(self, observations: list[TrapObservation]) -> np.ndarray:
        """(N, 2) rows of (arrival u px, time left s)."""
        y = run(self.net, self.features(observations))
        return np.column_stack(
            [(y[:, 0] + 1.0) * self.image_size_px[0] / 2.0, y[:, 1] * self.time_scale_s]
        )

    def predict(self, observation: TrapObservation) -> Prediction:
        """The arrival u and time left of the ball seen so."""
        u, t = self.predict_many([observation])[0]
        return Prediction(float(u), float(t))

    # --- serialisation ------------------------------------------------------------------
    def to_bytes(self) -> bytes:
        """torch.save of the net's tensors, numbers and lists only: loading runs no pickled code."""
        state = {
            "image_size_px": list(self.image_size_px),
            "time_scale_s": self.time_scale_s,
            "lag_s": self.lag_s,
            "hidden": HIDDEN,
            "net": self.net.state_dict(),
            "metrics": dict(self.metrics),
            "reach": None if self.reach is None else self.reach.to_list(),
        }
        return state_bytes(state)

    @classmethod
    def from_bytes(cls, payload: bytes) -> TrapPredictor:
        """The predictor :meth:`to_bytes` wrote; ValueError for bytes that are not one, a net of
        other shapes, or a non-positive image size, time scale or lag."""
        try:
            state = state_from_bytes(payload)
        except Exception as exc:  # torch raises unpickling, EOF and runtime errors alike
            raise ValueError(f"trap predictor: unreadable payload ({type(exc).__name__})") from exc
        if not isinstance(state, dict):
            raise ValueError("trap predictor: payload is not a predictor's state")
        try:
            size = (float(state["image_size_px"][0]), float(state["image_size_px"][1]))
            time_scale_s, lag_s = float(state["time_scale_s"]), float(state["lag_s"])
            hidden, weights = int(state["hidden"]), state["net"]
            metrics = {str(k): float(v) for k, v in state["metrics"].items()}
            reach = None if state["reach"] is None else ReachCalibration.from_list(state["reach"])
        except (KeyError, IndexError, TypeError, AttributeError) as exc:
            raise ValueError(f"trap predictor: missing or misshapen {exc}") from exc
        if min(*size, time_scale_s, lag_s) <= 0.0:
            raise ValueError(f"trap predictor: size {size}, time scale {time_scale_s}, lag {lag_s}")
        try:
            net = mlp(INPUTS, OUTPUTS, hidden)
            net.load_state_dict(weights)
        except (RuntimeError, TypeError, AttributeError) as exc:  # missing or misshapen weights
            message = " ".join(str(exc).split())
            raise ValueError(f"trap predictor: net: {message}") from exc
        return cls(size, time_scale_s, net.eval(), lag_s, metrics, reach)


def train_predictor(
    samples: list[TrapSample],
    image_size_px: tuple[float, float],
    seed: int = 0,
    steps: int = STEPS,
    held_out: float = 0.0,
    lag_s: float = LAG_S,
) -> TrapPredictor:
    """Train the arrival net by backprop; mean absolute errors on the training rolls, and on a
    ``held_out`` share of the rolls kept out of training, go into ``metrics``."""
    if not samples:
        raise ValueError("trap predictor: no samples")
    torch.manual_seed(seed)
    rng = np.random.default_rng(seed)
    rolls = np.array([s.roll for s in samples])
    names = np.unique(rolls)
    test_rolls = rng.permutation(names)[: round(held_out * len(names))]
    test = np.isin(rolls, test_rolls)
    train = ~test
    arrival = np.array([s.arrival_u_px for s in samples])
    time_left = np.array([s.time_left_s for s in samples])
    predictor = TrapPredictor(
        image_size_px=(float(image_size_px[0]), float(image_size_px[1])),
        time_scale_s=max(float(np.mean(time_left[train])), 1e-3),
        net=mlp(INPUTS, OUTPUTS, HIDDEN),
        lag_s=lag_s,
    )
    observations = [s.observation for s in samples]
    x = predictor.features(observations)
    y = predictor._targets(arrival, time_left)
    fit(predictor.net, x[train], y[train], steps, weight_decay=WEIGHT_DECAY)
    predictor.net.eval()
    predicted = predictor.predict_many(observations)
    predictor.metrics = {"samples": float(train.sum()), "rolls": float(len(names))}
    for name, rows in (("train", train), ("held_out", test)):
        if rows.any():
            u_err = np.abs(predicted[rows, 0] - arrival[rows])
            t_err = np.abs(predicted[rows, 1] - time_left[rows])
            predictor.metrics[f"{name}_arrival_err_px"] = float(u_err.mean())
            predictor.metrics[f"{name}_time_err_s"] = float(t_err.mean())
    return predictor


@dataclass(frozen=True)
class ReachCalibration:
    """Where the robot sees each foot at the arrival row, from its own trap runs: the image u
    at reach 0 and its change per metre of reach (left's negative, out is image left)."""

    left_u_px: float
    left_px_per_m: float
    right_u_px: float
    right_px_per_m: float
    max_reach_m: float
    catch_px: float
    """How far beside the foot's image the ball is still stopped (half a foot plus the ball)."""

    def __post_init__(self) -> None:
        if not self.left_u_px < self.right_u_px:
            raise ValueError(f"reach: left foot at u {self.left_u_px}, right at {self.right_u_px}")
        if not self.left_px_per_m < 0.0 < self.right_px_per_m:
            raise ValueError(
                f"reach: feet move {self.left_px_per_m} and {self.right_px_per_m} px/m outward"
            )
        if self.max_reach_m < 0.0 or self.catch_px < 0.0:
            raise ValueError(f"reach: max {self.max_reach_m} m, catch {self.catch_px} px")

    @classmethod
    def from_trials(
        cls,
        left: tuple[np.ndarray, np.ndarray],
        right: tuple[np.ndarray, np.ndarray],
        max_reach_m: float,
        catch_px: float,
    ) -> ReachCalibration:
        """Least-squares lines u = u0 + k·reach through each foot's (reaches m, image u px) of
        trap runs (two distinct reaches at least per foot)."""
        (left_k, left_u0), (right_k, right_u0) = (
            np.polyfit(np.asarray(r, dtype=np.float64), np.asarray(u, dtype=np.float64), 1)
            for r, u in (left, right)
        )
        return cls(
            float(left_u0), float(left_k), float(right_u0), float(right_k), max_reach_m, catch_px
        )

    def foot_u_px(self, primitive: str, reach_m: float) -> float:
        """Where the robot sees the foot of a trap with this reach, at the arrival row."""
        if primitive == LEFT:
            return self.left_u_px + self.left_px_per_m * reach_m
        return self.right_u_px + self.right_px_per_m * reach_m

    def to_list(self) -> list[float]:
        """The six numbers in field order, for the predictor's payload."""
        return [
            self.left_u_px,
            self.left_px_per_m,
            self.right_u_px,
            self.right_px_per_m,
            self.max_reach_m,
            self.catch_px,
        ]

    @classmethod
    def from_list(cls, values: list[float]) -> ReachCalibration:
        """The calibration :meth:`to_list` wrote; ValueError for another count or bad values."""
        if len(values) != 6:
            raise ValueError(f"reach: {len(values)} values, not 6")
        return cls(*(float(v) for v in values))


@dataclass(frozen=True)
class TrapChoice:
    """The trap primitive, its ``reach`` parameter and whether to start it now."""

    primitive: str
    reach_m: float
    start_now: bool


@dataclass(frozen=True)
class TrapDecision:
    """Prediction → trap: the foot on the ball's side of the body's middle, the reach that
    brings its image to the arrival u, and a start once the ball is due within ``lead_s``."""

    reach: ReachCalibration
    lead_s: float
    """The trap primitive's time to get the foot out (its weight shift and swing)."""
    period_s: float = 0.0
    """Time to the next prediction: start now when waiting for it would be late."""

    def choose(self, prediction: Prediction) -> TrapChoice | None:
        """The trap to run, or None when the ball passes beyond the foot's reach by more than
        ``catch_px`` (an unreachable ball: no trap)."""
        r, u = self.reach, prediction.arrival_u_px
        left = u < (r.left_u_px + r.right_u_px) / 2.0
        u0, k = (r.left_u_px, r.left_px_per_m) if left else (r.right_u_px, r.right_px_per_m)
        needed_m = (u - u0) / k
        if (needed_m - r.max_reach_m) * abs(k) > r.catch_px:
            return None
        reach_m = float(np.clip(needed_m, 0.0, r.max_reach_m))
        return TrapChoice(LEFT if left else RIGHT, reach_m, self.start_now(prediction))

    def start_now(self, prediction: Prediction) -> bool:
        """Whether the foot must start now to be out by the arrival."""
        return prediction.time_left_s - self.period_s <= self.lead_s
