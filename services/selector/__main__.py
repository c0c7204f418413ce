"""``python -m services.selector``: the selector service; its options are its settings."""

from services.runtime.entry import run
from services.selector.service import SelectorSettings, main

run(main, SelectorSettings, "python -m services.selector")
