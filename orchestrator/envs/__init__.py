"""Gymnasium environments over the sim and vision: ``gymnasium.make("visuomotor/Sketch-v0")``."""

from __future__ import annotations

import gymnasium

gymnasium.register(id="visuomotor/Sketch-v0", entry_point="orchestrator.envs.sketch:SketchEnv")
