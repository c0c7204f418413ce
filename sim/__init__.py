"""The pybullet world, robot specs, lenses, body firmware, referee and the sim service."""
