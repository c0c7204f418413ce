"""Biped firmware: leg IK, phase-based gait with a LIPM CoM, kick, trap, stand and idle."""
