"""What the brains perceive in the vision's cues and place on the floor: cues of a humanoid's
ball and receiver, a mobile robot's percepts and obstacle tracks, and the camera's geometry.
Several brains use them, so they live here and no brain imports another."""
