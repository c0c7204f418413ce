"""§4.3's avoidance by action categories."""

from __future__ import annotations

import numpy as np

from services.qlearner.actions import action_categories, avoidance_action


def test_avoidance_leaves_the_tracking_category() -> None:
    coefficients = np.array([[x, y] for x in (-2, -1, 1, 2) for y in (-2, -1, 1, 2)], float) * 5
    coefficients[:8, 0] -= 20  # two well separated halves in a1 …
    coefficients[::2, 1] += 30  # … and in a2: four clear groups
    categories = action_categories(coefficients)
    assert len(set(categories)) == 4
    values = np.linspace(0.0, 1.0, 16)
    rng = np.random.default_rng(0)
    chosen = avoidance_action(values, categories, rng)
    assert categories[chosen] != categories[15]
    others = np.flatnonzero(categories != categories[15])
    assert values[chosen] == values[others].min()
