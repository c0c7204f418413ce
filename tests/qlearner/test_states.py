"""Percepts to the seed's visual states."""

from __future__ import annotations

from schemas.cues import Blob, TrackedTarget
from services.models.q_table import LOST_LEFT, LOST_RIGHT
from services.perception.percepts import target_percept
from services.qlearner.states import Quantiser, describe_visual_state
from tests.perception.percept_scenes import CONFIG, cues_of, target_seen


def test_hand_made_tracker_outputs_map_to_the_documented_states() -> None:
    quantiser = Quantiser.for_target(CONFIG)
    percept = target_percept(target_seen(20, 30, 8), 160, 120, CONFIG)
    assert describe_visual_state(quantiser.visual_state(percept)) == "left/small/move-none/none"
    state = quantiser.visual_state(target_percept(target_seen(80, 40, 30), 160, 120, CONFIG))
    assert describe_visual_state(state) == "centre/medium/move-right/enlarge"
    assert quantiser.visual_state(target_percept(cues_of(), 160, 120, CONFIG)) == LOST_RIGHT
    quantiser.visual_state(target_percept(target_seen(30, 40, 30), 160, 120, CONFIG))
    assert quantiser.visual_state(None) == LOST_LEFT  # it left the view on the left
    blob = Blob(
        label="target", center_px=(80, 60), area_px=0.6 * 160 * 120, bbox_px=(0, 0, 160, 120)
    )
    close = target_percept(cues_of(blobs=[blob]), 160, 120, CONFIG)
    assert close is not None and close.touching and close.size_frac > CONFIG.large_from


def test_a_tracker_report_without_the_colour_blob_is_no_sighting() -> None:
    """Out of view, the tracker's whole-image search can lock onto floor texture."""
    phantom = TrackedTarget(label="target", lost=False, center_px=(40, 90), size_px=12)
    quantiser = Quantiser.for_target(CONFIG)
    quantiser.visual_state(target_percept(target_seen(30, 40, 30), 160, 120, CONFIG))
    assert target_percept(cues_of(targets=[phantom]), 160, 120, CONFIG) is None
    assert quantiser.visual_state(None) == LOST_LEFT
