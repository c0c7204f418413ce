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
"""A humanoid's static-scene flow per primitive, for self-motion compensation."""


def q_model(task: str) -> str:
    """The motion sketch's Q-table of a behaviour (``q_pursue``, ``q_track_obstacle``)."""
    return f"q_{task}"
