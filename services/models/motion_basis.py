"""Stage 1 of the motion sketch (motion-sketch paper §3): the robot's own floor-flow basis.

Pure numpy, no bus. The robot wanders in a nearly empty arena; for each of its actions it keeps
the floor flow of the 49 windows (7×7). :func:`lmeds_mean` averages the flows of one action with
least-median-of-squares outlier rejection (Rousseeuw 1984, the paper's "LMeS" after Meer et al.
1990); :func:`fit_basis` stacks the averages as the rows of P (actions × 98), decomposes
P = U S Eᵀ, computes E(K) and ΔE(K) exactly as the paper defines them, keeps the smallest K after
which one more component lowers the mean error by less than one pixel per window, and gives every
action its coefficients a^i_k = u_ik s_k. :func:`with_floor_noise` adds how far each window's
flow strays from that expectation in the empty arena (:class:`FloorNoise`), so stage 3 can tell
an obstacle from a window that is noisy anyway.
"""

from __future__ import annotations

import io
from dataclasses import dataclass, replace

import numpy as np

#: ΔE(K) below this (pixels per window) means component K adds nothing worth keeping (seed §3.2).
ONE_PIXEL = 1.0

#: Rousseeuw's consistency factor for the LMedS scale under Gaussian noise, and the cut-off.
_LMEDS_SCALE = 1.4826
_INLIER_SIGMAS = 2.5


def lmeds_mean(samples: np.ndarray, min_scale_px: float = 0.25) -> np.ndarray:
    """The robust mean flow of one action: samples (M×N×2, NaN where a window failed) → N×2.

    The location estimate is the least-median-of-squares one: of the samples, take as candidate
    centres the sample whose squared distance to the others has the smallest median (per
    window); its median residual gives the robust scale σ = 1.4826·sqrt(med r²); samples within
    2.5σ are averaged. Up to half the samples of a window may be outliers (breakdown point 50 %).
    A window with no finite sample is NaN.
    """
    flows = np.asarray(samples, dtype=np.float64)
    if flows.ndim != 3 or flows.shape[2] != 2:
        raise ValueError(f"samples must be M×N×2, got {flows.shape}")
    out = np.full(flows.shape[1:], np.nan)
    for window in range(flows.shape[1]):
        points = flows[:, window]
        points = points[np.isfinite(points).all(axis=1)]
        if len(points) == 0:
            continue
        d2 = ((points[:, None, :] - points[None, :, :]) ** 2).sum(axis=2)
        centre = points[int(np.argmin(np.median(d2, axis=1)))]
        r2 = ((points - centre) ** 2).sum(axis=1)
        scale = max(_LMEDS_SCALE * float(np.sqrt(np.median(r2))), min_scale_px)
        out[window] = points[r2 <= (_INLIER_SIGMAS * scale) ** 2].mean(axis=0)
    return out


def mean_error_px(flows: np.ndarray, approx: np.ndarray) -> float:
    """The paper's E(K): mean Euclidean error per window, (2 / mn) Σ_i Σ_j |v_ij − v_ij(K)|."""
    m, n = flows.shape
    diff = (flows - approx).reshape(m, n // 2, 2)
    return float(2.0 / (m * n) * np.linalg.norm(diff, axis=2).sum())


@dataclass(frozen=True)
class FloorNoise:
    """How one action's floor flow strays from its expectation, window by window, in the
    nearly empty arena of stage 1.

    Why: the far floor near the horizon is nearly flat and a quick turn carries the image
    edges' texture out of the block matcher's reach, so there windows fail to match or match
    wildly with nothing in view (in a wander of 800 actions the top row's windows stood out in
    26–66 % of the frames against the threshold on the residual alone); each phantom in the
    robot's path set off an avoidance and a pass, which took most coordination decisions.
    """

    scale_px: np.ndarray
    """Per window, the robust residual scale 1.4826·sqrt(median |v − v̂|²) of matched samples."""
    unmatched: np.ndarray
    """Per window, the fraction of samples it failed to match."""


@dataclass(frozen=True)
class MotionBasis:
    """The learned sensorimotor apparatus of the mobile robot."""

    actions: tuple[str, ...]
    """Primitive names, one per row of P."""
    flows_px: np.ndarray
    """P: actions × 2N averaged flows (x0, y0, x1, y1, …) in pixels per camera period."""
    singular_values: np.ndarray
    components: np.ndarray
    """Rows of Eᵀ: orthonormal flow patterns, each 2N."""
    coefficients: np.ndarray
    """actions × rank: a^i_k = u_ik s_k."""
    error_px: np.ndarray
    """E(K) for K = 1 … rank."""
    k: int
    centers_px: np.ndarray
    """N×2 window centres (x, y) the flows were measured at (for figures)."""
    noise_scale_px: np.ndarray | None = None
    unmatched: np.ndarray | None = None
    """actions × N :class:`FloorNoise` fields; None for a basis fitted without its samples."""

    @property
    def delta_error_px(self) -> np.ndarray:
        """ΔE(K): E(1) for K = 1, else E(K − 1) − E(K)."""
        return delta_error(self.error_px)

    def expected_flow_px(self, action: str) -> np.ndarray:
        """The floor flow of ``action`` rebuilt from the first K components (N×2)."""
        i = self.actions.index(action)
        flat = self.coefficients[i, : self.k] @ self.components[: self.k]
        return flat.reshape(-1, 2)

    def floor_noise(self, action: str) -> FloorNoise | None:
        """How ``action``'s floor flow strayed from :meth:`expected_flow_px` in stage 1."""
        if self.noise_scale_px is None or self.unmatched is None:
            return None
        i = self.actions.index(action)
        return FloorNoise(self.noise_scale_px[i], self.unmatched[i])

    def action_coefficients(self) -> np.ndarray:
        """(a1, a2, …, aK) per action (actions × K)."""
        return self.coefficients[:, : self.k]

    def to_bytes(self) -> bytes:
        """An .npz image of the basis for the model store."""
        buffer = io.BytesIO()
        noise = (
            {}
            if self.noise_scale_px is None or self.unmatched is None
            else {"noise_scale_px": self.noise_scale_px, "unmatched": self.unmatched}
        )
        np.savez(
            buffer,
            **noise,  # type: ignore[arg-type]
            actions=np.array(self.actions),
            flows_px=self.flows_px,
            singular_values=self.singular_values,
            components=self.components,
            coefficients=self.coefficients,
            error_px=self.error_px,
            k=np.array(self.k),
            centers_px=self.centers_px,
        )
        return buffer.getvalue()

    @classmethod
    def from_bytes(cls, payload: bytes) -> MotionBasis:
        """The basis :meth:`to_bytes` wrote; ValueError when its arrays' shapes do not fit
        together (A actions, N windows, rank R), so a bad basis is refused on load."""
        with np.load(io.BytesIO(payload), allow_pickle=False) as data:
            basis = cls(
                actions=tuple(str(a) for a in data["actions"]),
                flows_px=data["flows_px"],
                singular_values=data["singular_values"],
                components=data["components"],
                coefficients=data["coefficients"],
                error_px=data["error_px"],
                k=int(data["k"]),
                centers_px=data["centers_px"],
                noise_scale_px=data.get("noise_scale_px"),
                unmatched=data.get("unmatched"),
            )
        a, n, rank = len(basis.actions), len(basis.centers_px), len(basis.singular_values)
        expected = {
            "centers_px": (n, 2),
            "flows_px": (a, 2 * n),
            "singular_values": (rank,),
            "components": (rank, 2 * n),
            "coefficients": (a, rank),
            "error_px": (rank,),
            "noise_scale_px": (a, n),
            "unmatched": (a, n),
        }
        for name, shape in expected.items():
            array = getattr(basis, name)
            if array is not None and array.shape != shape:
                raise ValueError(f"motion basis {name} has shape {array.shape}, not {shape}")
        if not 1 <= basis.k <= rank:
            raise ValueError(f"motion basis keeps K={basis.k} of {rank} components")
        return basis


def delta_error(error_px: np.ndarray) -> np.ndarray:
    """ΔE(K) from E(K), K = 1 …"""
    return np.concatenate(([error_px[0]], -np.diff(error_px)))


def choose_k(delta_error_px: np.ndarray, threshold_px: float = ONE_PIXEL) -> int:
    """The number of components to keep: up to the last K whose ΔE(K) is at least 1 pixel."""
    kept = np.flatnonzero(np.asarray(delta_error_px) >= threshold_px)
    return int(kept[-1]) + 1 if len(kept) else 1


def fit_basis(actions: list[str], mean_flows_px: np.ndarray, centers_px: np.ndarray) -> MotionBasis:
    """SVD of P (actions × N × 2 averaged flows); windows NaN in any action are set to 0.

    A window that never matched carries no information on any action, so zeroing it changes
    no component's shape elsewhere.
    """
    flows = np.asarray(mean_flows_px, dtype=np.float64)
    if flows.ndim != 3 or flows.shape[0] != len(actions) or flows.shape[2] != 2:
        raise ValueError(f"need one N×2 flow per action, got {flows.shape} for {len(actions)}")
    p = np.nan_to_num(flows.reshape(len(actions), -1), nan=0.0)
    u, s, et = np.linalg.svd(p, full_matrices=False)
    coefficients = u * s
    errors = np.array(
        [mean_error_px(p, coefficients[:, :k] @ et[:k]) for k in range(1, len(s) + 1)]
    )
    k = choose_k(delta_error(errors))
    return MotionBasis(
        tuple(actions), p, s, et, coefficients, errors, k, np.asarray(centers_px, float)
    )


def with_floor_noise(basis: MotionBasis, samples: dict[str, np.ndarray]) -> MotionBasis:
    """``basis`` with each action's :class:`FloorNoise` from its samples (M×N×2, NaN where a
    window failed; an action without samples gets zero scale and no failures)."""
    n = len(basis.centers_px)
    scale, unmatched = np.zeros((len(basis.actions), n)), np.zeros((len(basis.actions), n))
    for i, action in enumerate(basis.actions):
        flows = np.asarray(samples.get(action, np.empty((0, n, 2))), dtype=np.float64)
        if len(flows) == 0:
            continue
        failed = ~np.isfinite(flows).all(axis=2)
        unmatched[i] = failed.mean(axis=0)
        r2 = np.where(failed, np.nan, ((flows - basis.expected_flow_px(action)) ** 2).sum(axis=2))
        seen = ~failed.all(axis=0)
        scale[i, seen] = _LMEDS_SCALE * np.sqrt(np.nanmedian(r2[:, seen], axis=0))
    return replace(basis, noise_scale_px=scale, unmatched=unmatched)
