"""What the brains learn and share: the learned model types with their codecs, and the one
registry of model names in the store and on the bus. Several brains use them (the learner
writes them, the vision, selector and qlearner read them), so they live here and no brain
imports another."""
