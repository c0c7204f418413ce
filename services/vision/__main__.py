"""``python -m services.vision``: the vision service; its options are its settings."""

from services.runtime.entry import run
from services.vision.service import VisionSettings, main

run(main, VisionSettings, "python -m services.vision")
