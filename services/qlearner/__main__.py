"""``python -m services.qlearner``: the qlearner service; its options are its settings."""

from services.qlearner.service import QLearnerSettings, main
from services.runtime.entry import run

run(main, QLearnerSettings, "python -m services.qlearner")
