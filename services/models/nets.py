"""The small nets the learned models share: a two-hidden-layer tanh MLP, fitted full-batch."""

from __future__ import annotations

import io
from typing import Any

import numpy as np
import torch
from torch import nn


def mlp(inputs: int, outputs: int, hidden: int = 16) -> nn.Sequential:
    """inputs → hidden → hidden → outputs, tanh between: enough for smooth maps of a few inputs."""
    return nn.Sequential(
        nn.Linear(inputs, hidden),
        nn.Tanh(),
        nn.Linear(hidden, hidden),
        nn.Tanh(),
        nn.Linear(hidden, outputs),
    )


def fit(
    net: nn.Module,
    x: np.ndarray,
    y: np.ndarray,
    steps: int,
    weight_decay: float = 0.1,
    huber_delta: float = 1.0,
    lr: float = 1e-2,
) -> None:
    """Full-batch backprop (AdamW on a Huber loss, robust to the odd glitch, cosine-annealed):
    the data sets are a few hundred rows."""
    xt, yt = torch.as_tensor(x, dtype=torch.float32), torch.as_tensor(y, dtype=torch.float32)
    optimiser = torch.optim.AdamW(net.parameters(), lr=lr, weight_decay=weight_decay)
    schedule = torch.optim.lr_scheduler.CosineAnnealingLR(optimiser, steps)
    for _ in range(steps):
        optimiser.zero_grad()
        loss = nn.functional.huber_loss(net(xt), yt, delta=huber_delta)
        loss.backward()
        optimiser.step()
        schedule.step()


def run(net: nn.Module, x: np.ndarray) -> np.ndarray:
    """The net's outputs for rows ``x``, as float64, without gradients."""
    with torch.no_grad():
        return net(torch.as_tensor(x, dtype=torch.float32)).numpy().astype(np.float64)


def state_bytes(state: dict[str, Any]) -> bytes:
    """A model's state (tensors, lists and numbers only) as ``torch.save`` bytes, so loading
    needs no pickled code."""
    buffer = io.BytesIO()
    torch.save(state, buffer)
    return buffer.getvalue()


def state_from_bytes(payload: bytes) -> Any:
    """What :func:`state_bytes` wrote, loaded with ``weights_only`` (no code runs); torch's
    unpickling and EOF errors propagate for the model to word."""
    return torch.load(io.BytesIO(payload), weights_only=True)
