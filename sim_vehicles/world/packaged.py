"""Where the packaged scenario files lie, found without importing the twin's package (the
simulator must never load it): ``<mavtwin>/scenarios``, or None when it is not installed."""

from __future__ import annotations

import importlib.util
from pathlib import Path


def packaged_scenarios() -> Path | None:
    spec = importlib.util.find_spec("mavtwin")  # a top-level lookup: runs none of its code
    if spec is None or not spec.submodule_search_locations:
        return None
    path = Path(next(iter(spec.submodule_search_locations))) / "scenarios"
    return path if path.is_dir() else None
