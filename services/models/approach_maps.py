"""A humanoid's approach maps (pass paper §2.3, §3.1): what its walking primitives do in view.

Pure core, no I/O. From babbling samples (r, a^i, Δr) — an object's image position before a
primitive, the primitive's parameters and the object's image motion over it — it trains, per
primitive i, a forward net f^i(r, a^i) → Δr (eq. 4/7) and an inverse net g_p^i(r, Δr) → a^i
(eq. 3/6), a 15×15 SOM over every (r, Δr) with the motion-primitive vector m_ij of each node
(g_m, eqs. 5 and 10), and Δr_max, the longest experienced flow (eq. 8), both over the whole
image and near each image position along each direction: a full stride brings a ball far ahead
a pixel or two closer, one at the feet ten, so one value for the image would ask a distant ball
for a flow no step gives. The ball's and the
receiver's samples train the same maps: the paper's point is that one model of the
environment's flow serves every object in view.

The SOM is MiniSom: a small, well-known implementation, fast enough here (measured: 10 k
iterations of a 15×15 map in 0.25 s); only its codebook is kept, so serving it needs numpy alone.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import torch
from minisom import MiniSom
from torch import nn

from schemas.commands import PrimitiveSpec
from services.models.nets import fit, mlp, run, state_bytes, state_from_bytes
from services.perception.cues import FEET_MARGIN_PX, OwnBody

SOM_SIDE = 15
#: Quantile of the experienced ball flow lengths taken as Δr_max: the plain maximum would be one
#: vision glitch (a blob swapped for another), so the top 2 % are left out.
DR_MAX_QUANTILE = 0.98
#: Flows longer than this times that quantile are vision glitches, left out of training.
GLITCH_FACTOR = 2.0
HIDDEN = 16
#: Weight decay and Huber scale (in units of the flow scale) of the nets' training: a primitive
#: has 60–110 samples, many of a distant ball whose flow is a pixel or two of blob noise, and
#: a few vision glitches (a blob cut by the feet); plain squared error on 32 hidden units fit
#: that noise and did worse on held-out forward walks than predicting their mean flow.
WEIGHT_DECAY = 0.1
HUBER_DELTA = 1.0
#: Ball samples nearest in the image whose flows give Δr_max there, and their quantile
#: (high, not the maximum: one vision glitch among them would be it).
DR_MAX_NEIGHBOURS = 30
DR_MAX_LOCAL_QUANTILE = 0.9
#: Floor of the local Δr_max: where no sample moved the ball the right way, n_step stays finite.
MIN_DR_MAX_PX = 0.5
#: Most steps :meth:`ApproachMaps.steps_to` counts (far more than an approach's 30).
MAX_STEPS = 200


def scaled(spec: PrimitiveSpec, a: np.ndarray) -> dict[str, float]:
    """Parameters in [0, 1] (clamped) to their ranges: the maps work in [0, 1] for every body."""
    a = np.clip(np.asarray(a, dtype=np.float64).ravel(), 0.0, 1.0)
    return {p.name: float(p.min + u * (p.max - p.min)) for p, u in zip(spec.params, a, strict=True)}


def unscaled(spec: PrimitiveSpec, params: dict[str, float]) -> np.ndarray:
    """A command's parameters back to [0, 1] of their ranges (the inverse of :func:`scaled`)."""
    return np.array([(params[p.name] - p.min) / max(p.max - p.min, 1e-9) for p in spec.params])


@dataclass
class Samples:
    """Babbling samples as arrays: one row per (object, primitive run)."""

    primitive: np.ndarray  # (N,) str
    params: np.ndarray  # (N, 2) parameters scaled to [0, 1] by their ranges
    r_px: np.ndarray  # (N, 2) object centre before the primitive
    dr_px: np.ndarray  # (N, 2) object motion over the primitive
    is_ball: np.ndarray  # (N,) bool

    def __len__(self) -> int:
        return len(self.primitive)

    def of(self, primitive: str) -> Samples:
        """Only the rows of one primitive."""
        return self.where(self.primitive == primitive)

    def where(self, keep: np.ndarray) -> Samples:
        """Only the rows where ``keep`` is true."""
        return Samples(
            self.primitive[keep],
            self.params[keep],
            self.r_px[keep],
            self.dr_px[keep],
            self.is_ball[keep],
        )


def _mlp() -> nn.Sequential:
    return mlp(4, 2, HIDDEN)


def _fit(net: nn.Module, x: np.ndarray, y: np.ndarray, steps: int) -> None:
    fit(net, x, y, steps, weight_decay=WEIGHT_DECAY, huber_delta=HUBER_DELTA)


@dataclass
class ApproachMaps:
    """Everything the selector needs for eqs. 8–12, plus where the robot kicks from."""

    primitives: list[str]
    image_size_px: tuple[float, float]
    dr_scale_px: float
    dr_max_px: float
    forward: dict[str, nn.Module]
    inverse: dict[str, nn.Module]
    som_codebook: np.ndarray  # (15, 15, 4) in the nets' normalised (r, Δr) space
    m: np.ndarray  # (15, 15, P) motion-primitive vectors m_ij (eq. 10)
    kick_targets_px: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    own_px: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    """Where the robot sees its own knees (:func:`services.perception.cues.own_body_px`)."""
    ball_r_px: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    ball_dr_px: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    """The ball's babbling positions and flows there, for :meth:`dr_max_at`."""
    metrics: dict[str, float] = field(default_factory=dict)

    @property
    def own_body(self) -> OwnBody:
        """Where the robot sees itself: its knees, and its legs at and below its feet's row."""
        rows = self.kick_targets_px[:, 1] if len(self.kick_targets_px) else np.array([math.inf])
        return OwnBody(self.own_px, float(rows.min()) - FEET_MARGIN_PX)

    @property
    def learned(self) -> list[str]:
        """The primitives with forward and inverse nets (one babbled under 8 times has none)."""
        return [p for p in self.primitives if p in self.forward and p in self.inverse]

    # --- normalisation: r to [-1, 1] of the image, Δr by the flow scale --------------------
    def _r(self, r_px: np.ndarray) -> np.ndarray:
        size = np.asarray(self.image_size_px)
        return 2.0 * np.atleast_2d(r_px) / size - 1.0

    def _dr(self, dr_px: np.ndarray) -> np.ndarray:
        return np.atleast_2d(dr_px) / self.dr_scale_px

    def predict_flow_px(self, primitive: str, r_px: np.ndarray, a: np.ndarray) -> np.ndarray:
        """f^i(r, a^i): the image motion of an object at ``r_px`` (rows) under parameters ``a``
        (scaled to [0, 1])."""
        x = np.hstack([self._r(r_px), np.atleast_2d(a)])
        return run(self.forward[primitive], x) * self.dr_scale_px

    def params_for(self, primitive: str, r_px: np.ndarray, dr_px: np.ndarray) -> np.ndarray:
        """g_p^i(r, Δr): parameters (scaled to [0, 1], not yet clamped) that give the flow."""
        return run(self.inverse[primitive], np.hstack([self._r(r_px), self._dr(dr_px)]))

    def dr_max_at(self, r_px: np.ndarray, toward: np.ndarray) -> float:
        """Δr_max of eq. 8 near ``r_px`` and along ``toward``: a high quantile of the ball's flow
        along that direction among the babbling samples nearest in the image (a turn sweeps a
        distant ball sideways by ten pixels, a full stride brings it one closer); the whole
        image's while too few were seen."""
        length = float(np.linalg.norm(toward))
        if len(self.ball_dr_px) < DR_MAX_NEIGHBOURS or length == 0.0:
            return self.dr_max_px
        distance = np.linalg.norm(self.ball_r_px - np.asarray(r_px).ravel()[:2], axis=1)
        nearest = np.argpartition(distance, DR_MAX_NEIGHBOURS - 1)[:DR_MAX_NEIGHBOURS]
        along = self.ball_dr_px[nearest] @ (np.asarray(toward).ravel() / length)
        local = float(np.quantile(along, DR_MAX_LOCAL_QUANTILE))
        return float(np.clip(local, MIN_DR_MAX_PX, self.dr_max_px))

    def steps_to(self, r_px: np.ndarray, target_px: np.ndarray) -> float:
        """n_step of eq. 8 through the local Δr_max field: steps of :meth:`dr_max_at` from
        ``r_px`` straight to ``target_px`` in the image, the last one fractional. A far ball
        moves a pixel a stride and one at the feet several, so ‖s_ball‖ over the Δr_max at the
        ball counted twice the steps a walk takes, and eq. 12's receiver term (n_step times the
        receiver's flow) then forbade every turn on the way."""
        r = np.asarray(r_px, dtype=np.float64).ravel()[:2]
        target = np.asarray(target_px, dtype=np.float64).ravel()[:2]
        for steps in range(MAX_STEPS):
            toward = target - r
            distance = float(np.linalg.norm(toward))
            step = self.dr_max_at(r, toward)
            if distance <= step:
                return steps + distance / step
            r = r + toward * (step / distance)
        return float(MAX_STEPS)

    def node(self, r_px: np.ndarray, dr_px: np.ndarray) -> tuple[int, int]:
        """The SOM node whose representational vector is nearest to (r, Δr)."""
        x = np.hstack([self._r(r_px), self._dr(dr_px)])[0]
        distance = ((self.som_codebook - x) ** 2).sum(axis=2)
        i, j = np.unravel_index(int(np.argmin(distance)), distance.shape)
        return int(i), int(j)

    def candidates(self, r_px: np.ndarray, dr_px: np.ndarray, radius: int = 0) -> list[str]:
        """g_m: the primitives whose m_ij is 1 at the nearest node that any primitive reached,
        or at any node within ``radius`` of it on the map (its SOM neighbours hold similar
        flows, so eq. 12 gets more than one primitive to weigh)."""
        x = np.hstack([self._r(r_px), self._dr(dr_px)])[0]
        distance = ((self.som_codebook - x) ** 2).sum(axis=2)
        distance[~self.m.any(axis=2)] = np.inf  # a node no sample mapped to proposes nothing
        i, j = np.unravel_index(int(np.argmin(distance)), distance.shape)
        near = self.m[max(i - radius, 0) : i + radius + 1, max(j - radius, 0) : j + radius + 1]
        used = np.asarray(near.any(axis=(0, 1)), dtype=bool)
        return [p for p, on in zip(self.primitives, used.tolist(), strict=True) if on]

    # --- serialisation ------------------------------------------------------------------
    def to_bytes(self) -> bytes:
        """torch.save of tensors, lists and numbers only, so loading needs no pickled code."""
        state = {
            "primitives": list(self.primitives),
            "image_size_px": list(self.image_size_px),
            "dr_scale_px": self.dr_scale_px,
            "dr_max_px": self.dr_max_px,
            "forward": {p: net.state_dict() for p, net in self.forward.items()},
            "inverse": {p: net.state_dict() for p, net in self.inverse.items()},
            "som_codebook": torch.as_tensor(self.som_codebook),
            "m": torch.as_tensor(self.m),
            "kick_targets_px": torch.as_tensor(self.kick_targets_px),
            "own_px": torch.as_tensor(self.own_px),
            "ball_r_px": torch.as_tensor(self.ball_r_px),
            "ball_dr_px": torch.as_tensor(self.ball_dr_px),
            "metrics": dict(self.metrics),
        }
        return state_bytes(state)

    @classmethod
    def from_bytes(cls, payload: bytes) -> ApproachMaps:
        """The maps :meth:`to_bytes` wrote; ValueError when a net, the SOM, m_ij or a point
        list does not have the shape the primitives and the nets' layers call for."""
        state = state_from_bytes(payload)
        primitives = [str(p) for p in state["primitives"]]

        def nets(kind: str) -> dict[str, nn.Module]:
            loaded: dict[str, nn.Module] = {}
            for name, weights in state[kind].items():
                if name not in primitives:
                    raise ValueError(f"approach maps: {kind} net of unknown primitive {name!r}")
                net = _mlp()
                try:
                    net.load_state_dict(weights)
                except RuntimeError as exc:  # missing, unexpected or misshapen weights
                    message = " ".join(str(exc).split())
                    raise ValueError(f"approach maps: {kind} net of {name}: {message}") from exc
                loaded[name] = net.eval()
            return loaded

        def points(name: str) -> np.ndarray:
            array = state[name].numpy()
            if array.ndim != 2 or array.shape[1] != 2:
                raise ValueError(f"approach maps: {name} has shape {array.shape}, not N×2")
            return array

        som_codebook, m = state["som_codebook"].numpy(), state["m"].numpy().astype(bool)
        if som_codebook.ndim != 3 or som_codebook.shape[2] != 4:
            raise ValueError(f"approach maps: SOM codebook has shape {som_codebook.shape}")
        if m.shape != (*som_codebook.shape[:2], len(primitives)):
            raise ValueError(
                f"approach maps: m has shape {m.shape} for a {som_codebook.shape[:2]} SOM "
                f"and {len(primitives)} primitives"
            )
        ball_r_px, ball_dr_px = points("ball_r_px"), points("ball_dr_px")
        if len(ball_r_px) != len(ball_dr_px):
            raise ValueError(
                f"approach maps: {len(ball_r_px)} ball positions, {len(ball_dr_px)} flows"
            )
        return cls(
            primitives=primitives,
            image_size_px=(float(state["image_size_px"][0]), float(state["image_size_px"][1])),
            dr_scale_px=float(state["dr_scale_px"]),
            dr_max_px=float(state["dr_max_px"]),
            forward=nets("forward"),
            inverse=nets("inverse"),
            som_codebook=som_codebook,
            m=m,
            kick_targets_px=points("kick_targets_px"),
            own_px=points("own_px"),
            ball_r_px=ball_r_px,
            ball_dr_px=ball_dr_px,
            metrics={k: float(v) for k, v in state["metrics"].items()},
        )


def label_som(
    codebook: np.ndarray, x: np.ndarray, primitive_index: np.ndarray, count: int
) -> np.ndarray:
    """m_ij (eq. 10): element k of node (i, j) is 1 when a sample of primitive k maps there."""
    distance = ((x[:, None, None, :] - codebook[None]) ** 2).sum(axis=3)
    flat = distance.reshape(len(x), -1).argmin(axis=1)
    m = np.zeros((*codebook.shape[:2], count), dtype=bool)
    rows, cols = np.unravel_index(flat, codebook.shape[:2])
    m[rows, cols, primitive_index] = True
    return m


def without_glitches(samples: Samples) -> Samples:
    """The samples less those whose flow is longer than GLITCH_FACTOR times the 98 % quantile:
    a blob swapped for another (the partner far ahead for the robot's own knee at the bottom
    of the view) jumps 75 px, where a step moves anything 20 px at most, and a few such rows
    made a forward net worse than the mean flow (9 px held-out error)."""
    if not len(samples):
        return samples
    lengths = np.linalg.norm(samples.dr_px, axis=1)
    return samples.where(lengths <= GLITCH_FACTOR * np.quantile(lengths, DR_MAX_QUANTILE))


def train_maps(
    samples: Samples,
    primitives: list[str],
    image_size_px: tuple[float, float],
    kick_targets_px: np.ndarray,
    seed: int = 0,
    own_px: np.ndarray | None = None,
    steps: int = 500,
    som_iterations: int = 10_000,
    held_out: float = 0.2,
) -> ApproachMaps:
    """Train every map from the samples; held-out errors go into ``metrics``.

    A primitive with fewer than 8 samples gets no nets and never becomes a candidate.
    """
    torch.manual_seed(seed)
    rng = np.random.default_rng(seed)
    samples = without_glitches(samples)
    ball_lengths = np.linalg.norm(samples.dr_px[samples.is_ball], axis=1)
    lengths = ball_lengths if len(ball_lengths) else np.linalg.norm(samples.dr_px, axis=1)
    dr_max_px = float(np.quantile(lengths, DR_MAX_QUANTILE)) if len(lengths) else 1.0
    maps = ApproachMaps(
        primitives=list(primitives),
        image_size_px=image_size_px,
        dr_scale_px=max(float(np.std(samples.dr_px)), 1e-3) if len(samples) else 1.0,
        dr_max_px=dr_max_px,
        forward={},
        inverse={},
        som_codebook=np.zeros((SOM_SIDE, SOM_SIDE, 4)),
        m=np.zeros((SOM_SIDE, SOM_SIDE, len(primitives)), dtype=bool),
        kick_targets_px=np.asarray(kick_targets_px, dtype=np.float64).reshape(-1, 2),
        own_px=np.zeros((0, 2)) if own_px is None else np.asarray(own_px).reshape(-1, 2),
        ball_r_px=samples.r_px[samples.is_ball].astype(np.float64).reshape(-1, 2),
        ball_dr_px=samples.dr_px[samples.is_ball].astype(np.float64).reshape(-1, 2),
        metrics={"samples": float(len(samples)), "dr_max_px": dr_max_px},
    )
    trained = []
    for primitive in primitives:
        mine = samples.of(primitive)
        if len(mine) < 8:
            continue
        trained.append(primitive)
        r, dr, a = maps._r(mine.r_px), maps._dr(mine.dr_px), mine.params
        order = rng.permutation(len(mine))
        cut = max(1, round(held_out * len(mine)))
        test, train = order[:cut], order[cut:]
        forward, inverse = _mlp(), _mlp()
        _fit(forward, np.hstack([r, a])[train], dr[train], steps)
        _fit(inverse, np.hstack([r, dr])[train], a[train], steps)
        maps.forward[primitive], maps.inverse[primitive] = forward.eval(), inverse.eval()
        predicted = run(forward, np.hstack([r, a])[test]) * maps.dr_scale_px
        error = np.linalg.norm(predicted - mine.dr_px[test], axis=1)
        maps.metrics[f"forward_err_px/{primitive}"] = float(error.mean())
        baseline = np.linalg.norm(mine.dr_px[test] - mine.dr_px[train].mean(axis=0), axis=1)
        maps.metrics[f"forward_mean_err_px/{primitive}"] = float(baseline.mean())
        maps.metrics[f"samples/{primitive}"] = float(len(mine))
    known = np.isin(samples.primitive, trained)
    if known.any():
        x = np.hstack([maps._r(samples.r_px[known]), maps._dr(samples.dr_px[known])])
        som = MiniSom(SOM_SIDE, SOM_SIDE, 4, sigma=1.5, learning_rate=0.5, random_seed=seed)
        som.pca_weights_init(x)
        som.train_random(x, som_iterations)
        maps.som_codebook = som.get_weights().copy()
        index = np.array([primitives.index(p) for p in samples.primitive[known]])
        maps.m = label_som(maps.som_codebook, x, index, len(primitives))
        maps.metrics["som_nodes_used"] = float(maps.m.any(axis=2).sum())
    return maps
