"""The forward nets corrected in play: what each approach step really did, remembered where it
was done (pass paper §3: the maps are updated trial by trial).

Pure core, no I/O. Babbling places the ball 0.2–1.3 m ahead, so near the feet f^i(r, a) is an
extrapolation, and a wrong one repeats: a turn predicted to bring the ball in that sweeps it
out, undone by the opposite turn, again and again. After every approach primitive the selector
keeps the residual (the flow it saw less the flow f^i predicted) at (r, a); a prediction is then
f^i(r, a) plus the kernel-weighted mean of its primitive's residuals near (r, a), shrunk towards
zero where few lie near (locally weighted regression of the nets' error, the classic way to
adapt a learned model online).
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass, field

import numpy as np


@dataclass(frozen=True)
class Residual:
    """One primitive's error at one place: where the object was, the parameters, the error."""

    r_px: np.ndarray
    a: np.ndarray
    error_px: np.ndarray


@dataclass
class FlowCorrection:
    """Residuals of the forward nets per primitive, the newest ``size`` kept."""

    radius_px: float = 5.0
    """How far in the image a residual still speaks for a prediction (the kernel's σ)."""
    radius_a: float = 0.25
    """How far in parameter space (each in [0, 1]) it still speaks."""
    prior: float = 0.3
    """Weight of the nets' own answer (zero error): one residual right here corrects by 77 %."""
    size: int = 256
    kept: dict[str, deque[Residual]] = field(default_factory=dict)

    def add(self, primitive: str, r_px: np.ndarray, a: np.ndarray, error_px: np.ndarray) -> None:
        """What ``primitive`` at ``a`` did to an object at ``r_px``, less what f^i said."""
        residuals = self.kept.setdefault(primitive, deque(maxlen=self.size))
        residuals.append(Residual(np.asarray(r_px, float), np.asarray(a, float), error_px))

    def of(self, primitive: str, r_px: np.ndarray, a: np.ndarray) -> np.ndarray:
        """The correction to add to f^i at each row of (``r_px``, ``a``): N×2 pixels."""
        r, params = np.atleast_2d(r_px), np.atleast_2d(a)
        residuals = self.kept.get(primitive)
        if not residuals:
            return np.zeros((len(params), 2))
        at = np.stack([x.r_px for x in residuals])
        done = np.stack([x.a for x in residuals])
        error = np.stack([x.error_px for x in residuals])
        d_r = ((r[:, None, :] - at[None]) ** 2).sum(-1) / self.radius_px**2
        d_a = ((params[:, None, :] - done[None]) ** 2).sum(-1) / self.radius_a**2
        weight = np.exp(-0.5 * (d_r + d_a))
        return np.asarray((weight @ error) / (weight.sum(axis=1, keepdims=True) + self.prior))

    def clear(self) -> None:
        """Forget every residual (new nets: the old errors were theirs)."""
        self.kept.clear()
