"""``python -m services.behavior``: the behavior service; its options are its settings."""

from services.behavior.service import BehaviorSettings, main
from services.runtime.entry import run

run(main, BehaviorSettings, "python -m services.behavior")
