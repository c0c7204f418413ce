"""The model store's and the bus's names of the learned models (one registry)."""

BASIS_MODEL = "motion_basis"
"""The motion sketch's flow basis (stage 1)."""
MAPS_MODEL = "approach_maps"
"""A humanoid's forward and inverse nets, SOM and m_ij."""
KICK_MODEL = "kick_net"
"""A humanoid's kick net: ball and pole in view → kick parameters."""
TRAP_MODEL = "trap_predictor"
"""A humanoid's arrival predictor of a rolling ball, with its reach calibration."""
STATIC_FLOW_MODEL = "static_flow"
"""A humanoid's static-scene flow per walking primitive, for self-motion compensation."""
KICK_FLOW_MODEL = "kick_static_flow"
"""A humanoid's static-scene flow per frame of each kick, learned from its own kicks."""
STATIC_FLOW_MODELS = (STATIC_FLOW_MODEL, KICK_FLOW_MODEL)
"""The models the vision compensates self-motion with."""


def q_model(task: str) -> str:
    """The motion sketch's Q-table of a behaviour (``q_pursue``, ``q_track_obstacle``)."""
    return f"q_{task}"
