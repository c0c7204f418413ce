"""A humanoid's kick net (pass paper §3.2): what it sees before a kick → the kick's parameters.

Direct inverse modelling: after each kick the robot knows where in its view the kicked ball
went (the image point where its self-motion-compensated trace crossed the pole's image row)
and how long it took to get there (its pace), so the kick it made is the right kick for a pole
standing there and a ball wanted there that soon. The net learns (ball, reached point, time)
→ parameters from every kick so far and is asked (ball, pole, time wanted) → parameters: the
direction sets where the ball goes, the swing how soon it gets there (a pass that takes longer
arrives slower). Inputs are image fractions and seconds, outputs the parameters scaled to
[0, 1], so no body or camera is special. Why this form and not a forward model inverted by
search: the direction and the swing each set their outcome monotonically, so the inverse is a
function, and one net evaluation per kick is all a selector needs.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from pickle import UnpicklingError

import numpy as np
import torch
from torch import nn

from schemas.commands import PrimitiveSpec
from services.models.nets import fit, mlp, run, state_bytes, state_from_bytes

#: Backprop steps per update, on every kick so far, continuing from the net as it was.
STEPS = 200
LR = 1e-2
#: Exploration noise (in parameter units) of the first kick, halved every ``HALF_LIFE`` kicks:
#: the first kicks of an untrained net would all be alike, and an inverse model learns only
#: the outcomes it has seen.
EXPLORE = 0.25
HALF_LIFE = 4.0
#: Seconds of roll that the net's time input spans (a kick is watched for 4 s).
TIME_SCALE_S = 4.0
#: The net's inputs: the ball's and the reached point's image fractions, the time.
INPUTS = 5
PACE_FRACTION = 0.8
"""The pace is timed to the image row this far from the ball's row to the target's: short of
the pole's base row, which a ball stopped by the pole lies below (its centre is nearer and
lower than the pole's foot), so a kick that hits is timed too."""


def pace_row_px(
    ball_px: Sequence[float] | np.ndarray, point_px: Sequence[float] | np.ndarray
) -> float:
    """The image row a kick's pace is timed to, for a ball and a target seen there."""
    return float(ball_px[1]) - PACE_FRACTION * (float(ball_px[1]) - float(point_px[1]))


@dataclass(frozen=True)
class KickRanges:
    """Each kick parameter's range over both feet's kicks: the net's [0, 1] spans it, so one
    value means the same swing whichever foot kicks (each foot's own range may differ)."""

    names: list[str]
    low: np.ndarray
    high: np.ndarray

    @classmethod
    def of(cls, kicks: list[PrimitiveSpec]) -> KickRanges:
        names = [p.name for p in kicks[0].params] if kicks else []
        ranges = [[q for k in kicks for q in k.params if q.name == name] for name in names]
        low = np.array([min(q.min for q in r) for r in ranges])
        return cls(names, low, np.array([max(q.max for q in r) for r in ranges]))

    def unit(self, params: dict[str, float]) -> tuple[float, ...]:
        """Parameter values scaled to [0, 1] of these ranges."""
        values = np.array([params[name] for name in self.names])
        return tuple(float(u) for u in (values - self.low) / (self.high - self.low))

    def values(self, a: np.ndarray, spec: PrimitiveSpec) -> dict[str, float]:
        """Scaled values back to parameters, kept within ``spec``'s own ranges."""
        values = self.low + np.clip(a, 0.0, 1.0) * (self.high - self.low)
        return {
            p.name: float(np.clip(v, p.min, p.max))
            for p, v in zip(spec.params, values, strict=True)
        }


@dataclass(frozen=True)
class KickSample:
    """One kick: the ball before it, where its trace crossed the pole's row, the parameters, and
    how many seconds after it started rolling it reached :func:`pace_row_px`
    (:meth:`KickTrace.rolling_s`)."""

    ball_px: tuple[float, float]
    reached_px: tuple[float, float]
    params: tuple[float, ...]
    """The kick's parameters scaled to [0, 1] of the :class:`KickRanges`."""
    rolling_s: float


@dataclass
class KickNet:
    """The kick primitive's parameters from the ball's and the pole's image positions."""

    image_size_px: tuple[int, int]
    param_names: list[str]
    samples: list[KickSample] = field(default_factory=list)
    net: nn.Module | None = None
    metrics: dict[str, float] = field(default_factory=dict)

    def _x(
        self, ball_px: np.ndarray, point_px: np.ndarray, rolling_s: np.ndarray | float
    ) -> np.ndarray:
        size = np.asarray(self.image_size_px, dtype=np.float64)
        ball = 2.0 * np.atleast_2d(ball_px) / size - 1.0
        point = 2.0 * np.atleast_2d(point_px) / size - 1.0
        time = np.asarray(rolling_s, dtype=np.float64).reshape(-1, 1) / TIME_SCALE_S
        return np.hstack([ball, point, time])

    def params_for(self, ball_px: np.ndarray, pole_px: np.ndarray, rolling_s: float) -> np.ndarray:
        """The scaled parameters in [0, 1] that send the ball at the pole to get there
        ``rolling_s`` after it starts (the middle of the range before any kick)."""
        if self.net is None:
            return np.full(len(self.param_names), 0.5)
        return np.clip(run(self.net, self._x(ball_px, pole_px, rolling_s))[0], 0.0, 1.0)

    def aims_at(self, ball_px: np.ndarray, point_px: np.ndarray, margin_rad: float) -> bool:
        """Whether a kick from ``ball_px`` can be aimed at ``point_px``: its image bearing from
        the ball lies within those of the kicks learned from, ``margin_rad`` inside them."""
        if not self.samples:
            return False
        learned = [_bearing(s.ball_px, s.reached_px) for s in self.samples]
        bearing = _bearing(ball_px, point_px)
        return min(learned) + margin_rad <= bearing <= max(learned) - margin_rad

    def explore(self, params: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        """``params`` with the exploration noise due at this many kicks, kept in [0, 1]."""
        scale = EXPLORE * 0.5 ** (len(self.samples) / HALF_LIFE)
        return np.clip(params + rng.normal(0.0, scale, len(params)), 0.0, 1.0)

    def learn(self, sample: KickSample, seed: int = 0) -> None:
        """Add one kick and go on training on every kick so far (backprop after every trial);
        ``seed`` sets the first kick's initial weights."""
        if len(sample.params) != len(self.param_names):
            raise ValueError(f"{len(sample.params)} parameters, the kick has {self.param_names}")
        self.samples.append(sample)
        ball = np.array([s.ball_px for s in self.samples])
        reached = np.array([s.reached_px for s in self.samples])
        times = np.array([s.rolling_s for s in self.samples])
        y = np.array([s.params for s in self.samples])
        if self.net is None:
            torch.manual_seed(seed)
            self.net = mlp(INPUTS, len(self.param_names))
        net, x = self.net, self._x(ball, reached, times)
        fit(net, x, y, STEPS, weight_decay=0.0, lr=LR)
        error = np.abs(run(net, x) - y).mean()
        self.metrics = {"kicks": float(len(self.samples)), "train_error": float(error)}

    # --- serialisation ------------------------------------------------------------------
    def to_bytes(self) -> bytes:
        """torch.save of tensors, lists and numbers only, so loading needs no pickled code."""
        state = {
            "image_size_px": list(self.image_size_px),
            "param_names": list(self.param_names),
            "ball_px": _rows([s.ball_px for s in self.samples], 2),
            "reached_px": _rows([s.reached_px for s in self.samples], 2),
            "rolling_s": _rows([(s.rolling_s,) for s in self.samples], 1),
            "params": _rows([s.params for s in self.samples], len(self.param_names)),
            "net": None if self.net is None else self.net.state_dict(),
            "metrics": dict(self.metrics),
        }
        return state_bytes(state)

    @classmethod
    def from_bytes(cls, payload: bytes) -> KickNet:
        """The net :meth:`to_bytes` wrote; ValueError when its parts do not fit together."""
        try:
            state = state_from_bytes(payload)
            names = [str(n) for n in state["param_names"]]
            width, height = (int(v) for v in state["image_size_px"])
            ball, reached = state["ball_px"].numpy(), state["reached_px"].numpy()
            times, params = state["rolling_s"].numpy(), state["params"].numpy()
            net = None
            if state["net"] is not None:
                net = mlp(INPUTS, len(names))
                net.load_state_dict(state["net"])
        except (KeyError, TypeError, RuntimeError, ValueError, EOFError, UnpicklingError) as exc:
            raise ValueError(f"not a kick net: {exc}") from None
        count = len(params)
        if ball.shape != (count, 2) or reached.shape != (count, 2) or times.shape != (count, 1):
            raise ValueError(
                f"kick net: {count} kicks but points of {ball.shape}, {reached.shape}, "
                f"times of {times.shape}"
            )
        if params.shape != (count, len(names)):
            raise ValueError(f"kick net: parameters {params.shape}, names {names}")
        samples = [
            KickSample(
                (float(b[0]), float(b[1])),
                (float(r[0]), float(r[1])),
                tuple(map(float, p)),
                float(t[0]),
            )
            for b, r, p, t in zip(ball, reached, params, times, strict=True)
        ]
        metrics = {str(k): float(v) for k, v in state["metrics"].items()}
        return cls((width, height), names, samples, net, metrics)


def _rows(values: list[tuple[float, ...]], width: int) -> torch.Tensor:
    """``values`` as a float64 tensor of ``width`` columns (also when empty)."""
    return torch.as_tensor(np.array(values, dtype=np.float64).reshape(-1, width))


def _bearing(
    ball_px: Sequence[float] | np.ndarray, point_px: Sequence[float] | np.ndarray
) -> float:
    """The image direction from the ball to a point: 0 straight up the image, + to the right."""
    return math.atan2(
        float(point_px[0]) - float(ball_px[0]), float(ball_px[1]) - float(point_px[1])
    )
