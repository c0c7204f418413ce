"""The progress reward."""

from __future__ import annotations

from services.perception.percepts import Percept
from services.qlearner.shaping import Shaping, potential


def test_progress_pays_for_a_nearer_more_central_sighting_and_losing_it_costs() -> None:
    shaping = Shaping()
    far, near = Percept(0.5, 0.09), Percept(0.5, 0.3)
    assert shaping.progress(far, near) > 0.0 > shaping.progress(near, far)
    assert shaping.progress(Percept(0.1, 0.09), far) > 0.0  # centring it
    assert shaping.progress(None, near) == shaping.progress(None, None) == 0.0
    assert shaping.progress(near, None) < 0.0
    assert potential(Percept(0.5, 12 / 49), shaping, area=True) > potential(
        Percept(0.5, 3 / 49), shaping, area=True
    )
