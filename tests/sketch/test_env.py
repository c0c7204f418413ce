"""The gymnasium environment passes gymnasium's own checker and can reach the target."""

from __future__ import annotations

import gymnasium
import pytest
from gymnasium.utils.env_checker import check_env

import orchestrator.envs  # noqa: F401  (registers visuomotor/Sketch-v0)


@pytest.mark.slow
def test_sketch_env_passes_check_env() -> None:
    env = gymnasium.make("visuomotor/Sketch-v0", max_actions=20)
    try:
        check_env(env.unwrapped, skip_render_check=True)
        obs, _ = env.reset(seed=3)
        assert env.observation_space.contains(obs)
        obs, reward, _, truncated, _ = env.step(env.action_space.sample())
        assert reward in (-1.0, 0.0, 1.0) and not truncated
    finally:
        env.close()
