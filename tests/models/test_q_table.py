"""The Q-table: one-step Q-learning, its coarse table, replay and its codec."""

from __future__ import annotations

import numpy as np
import pytest

from services.models.q_table import LOST_RIGHT, QTable, coarse_state


def test_q_learning_finds_the_shortest_way_along_a_chain() -> None:
    """States 0…5 of a chain, actions left/right, reward 1 on reaching state 5."""
    table = QTable(actions=2, gamma=0.9, alpha=0.5)
    rng = np.random.default_rng(0)
    for _ in range(300):
        s = int(rng.integers(5))
        while s != 5:
            a = table.choose(s, 0.3, rng)
            s_next = min(s + 1, 5) if a == 1 else max(s - 1, 0)
            table.learn(s, a, float(s_next == 5), s_next, s_next == 5)
            s = s_next
    assert [table.greedy(s, rng) for s in range(5)] == [1] * 5
    np.testing.assert_allclose(table.q[:5, 1], 0.9 ** np.arange(4, -1, -1), atol=1e-3)


def test_unvisited_states_back_off_to_the_same_view_with_other_last_actions() -> None:
    table = QTable(actions=3)
    table.update(table.state(7, 0), 2, 1.0, table.state(7, 0), True)
    assert table.greedy(table.state(7, 1), np.random.default_rng(0)) == 2
    replayed = QTable(actions=3)
    replayed.learn(0, 1, 0.0, 3, False)
    replayed.learn(3, 2, 1.0, 3, True)
    replayed.q[:] = 0.0
    replayed.replay(sweeps=1)  # one bootstrap step per sweep
    assert replayed.q[0, 1] == 0.0 and replayed.q[3, 2] == 1.0
    replayed.replay(sweeps=1)
    assert replayed.q[0, 1] == 0.9
    noisy = QTable(actions=2)
    for reward in (0.0, 1.0, 0.0, 1.0):  # replay weighs every sample, not the last ones
        noisy.learn(0, 0, reward, 0, True)
    noisy.replay(sweeps=3)
    assert noisy.q[0, 0] == 0.5


def test_the_coarse_table_answers_for_actions_the_full_state_has_not_tried() -> None:
    table = QTable(actions=3, min_visits=2)
    for visual in (9, 10, 11):  # left/medium, three different changes: action 1 always pays
        table.update(table.state(visual, 0), 1, 1.0, table.state(visual, 0), True)
    fresh = table.state(12, 2)  # left/medium too, with other changes and last action
    assert coarse_state(12) == 1 and table.coarse_visits[1, 1] == 3
    np.testing.assert_allclose(table.values(fresh), table.coarse_q[1])
    assert table.greedy(fresh, np.random.default_rng(0)) == 1
    assert coarse_state(LOST_RIGHT) == 10
    table.update(fresh, 0, 0.2, fresh, True)
    table.update(fresh, 0, 0.2, fresh, True)  # tried twice: its own value now
    assert table.values(fresh)[0] == table.q[fresh, 0]
    np.testing.assert_allclose(table.values(fresh, coarse_only=True), table.coarse_q[1])
    restored = QTable.from_bytes(table.to_bytes())
    np.testing.assert_array_equal(restored.coarse_q, table.coarse_q)
    np.testing.assert_array_equal(restored.values(fresh), table.values(fresh))


def test_values_from_a_sample_or_two_neither_win_the_policy_nor_the_bootstrap() -> None:
    """Coarse state 1 (left/medium): action 0 tried once and lucky, action 1 tried often."""
    table = QTable(actions=3, min_visits=5)
    here, there = table.state(0, 0), table.state(9, 0)  # left/small leads to left/medium
    table.learn(there, 0, 0.9, there, True)
    for _ in range(6):
        table.learn(there, 1, 0.5, there, True)
        table.learn(here, 2, 0.0, there, False)
    table.replay(sweeps=3)
    assert table.coarse_q[1, 0] > table.coarse_q[1, 1]
    assert table.greedy(there, np.random.default_rng(0), coarse_only=True) == 1
    np.testing.assert_allclose(table.coarse_q[0, 2], 0.9 * 0.5)  # not 0.9 × 0.9
    np.testing.assert_allclose(table.q[here, 2], 0.9 * 0.9)  # the full state tried both


def test_a_q_table_of_another_shape_is_refused_on_load() -> None:
    payload = QTable(actions=9).to_bytes()
    assert QTable.from_bytes(payload, actions=9).q.shape == (83 * 9, 9)
    with pytest.raises(ValueError, match="Q-table has 9 actions, expected 25"):
        QTable.from_bytes(payload, actions=25)
    table = QTable(actions=9)
    table.coarse_visits = np.zeros((11, 8), dtype=np.int64)
    with pytest.raises(ValueError, match=r"coarse_visits has shape \(11, 8\), not \(11, 9\)"):
        QTable.from_bytes(table.to_bytes())
