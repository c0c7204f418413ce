"""``python -m sim``: run the sim service; its options are its settings (``--help``)."""

from services.runtime.entry import run
from sim.service import SimSettings, main

run(main, SimSettings, "python -m sim")
