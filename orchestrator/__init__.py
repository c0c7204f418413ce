"""CLI, the built-in compose launcher, experiment phases, recorder and reports."""
