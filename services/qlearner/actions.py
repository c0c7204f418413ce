"""The motion-sketch paper's avoidance (§4.3): the actions grouped into categories by k-means in
(a1, a2), and the action that leaves the obstacle-tracking action's category."""

from __future__ import annotations

import numpy as np


def action_categories(coefficients: np.ndarray, categories: int = 4, seed: int = 0) -> np.ndarray:
    """k-means of the actions in (a1, a2) (§4.3 (1), Fig. 7b): a category index per action.

    Farthest-point initialisation makes it deterministic; Lloyd iterations until stable.
    """
    points = np.asarray(coefficients, dtype=np.float64)[:, :2]
    rng = np.random.default_rng(seed)
    centres = [points[int(rng.integers(len(points)))]]
    while len(centres) < categories:
        d2 = np.min([((points - c) ** 2).sum(axis=1) for c in centres], axis=0)
        centres.append(points[int(np.argmax(d2))])
    centre = np.array(centres)
    labels = np.full(len(points), -1)
    for _ in range(100):
        new = np.argmin(((points[:, None] - centre[None]) ** 2).sum(axis=2), axis=1)
        if np.array_equal(new, labels):
            break
        labels = new
        centre = np.array(
            [
                points[labels == k].mean(axis=0) if (labels == k).any() else centre[k]
                for k in range(categories)
            ]
        )
    return labels


def avoidance_action(
    track_values: np.ndarray, categories: np.ndarray, rng: np.random.Generator
) -> int:
    """§4.3 (2)–(3): the category Ct of the obstacle-tracking action; outside Ct, the action
    with the smallest obstacle-tracking value (ties at random)."""
    values = np.asarray(track_values)
    best = np.flatnonzero(values >= values.max() - 1e-12)
    tracking = int(rng.choice(best))
    others = np.flatnonzero(categories != categories[tracking])
    lowest = others[values[others] <= values[others].min() + 1e-12]
    return int(rng.choice(lowest))
