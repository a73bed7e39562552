"""The compiled tick's C sources and their hash (read by setup.py by path, and by fast.py).

No imports beyond the standard library: setup.py loads this file on its own, before pavsig or
its dependencies are installed.
"""

from __future__ import annotations

import hashlib
from pathlib import Path

#: The folder of the C sources, relative to the repository root.
FOLDER = Path("pavsig_sim/loop/fasttick")
SOURCES = (
    "module.c",
    "trial.c",
    "motion.c",
    "twins.c",
    "plant_twin.c",
    "kernel.c",
    "plant.c",
    "learn.c",
    "lookahead.c",
    "latency.c",
    "rows.c",
)
HEADERS = ("fasttick.h",)


def source_hash(folder: Path) -> str:
    """SHA-256 of the C sources in `folder` (compiled into the module, so that a build older
    than its sources can be told apart)."""
    h = hashlib.sha256()
    for name in sorted((*SOURCES, *HEADERS)):
        h.update(name.encode() + b"\0" + (folder / name).read_bytes())
    return h.hexdigest()
