"""``python -m services.learner``: the learner service; its options are its settings."""

from services.learner.service import LearnerSettings, main
from services.runtime.entry import run

run(main, LearnerSettings, "python -m services.learner")
