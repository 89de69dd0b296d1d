"""Which code and which machine made a result: every result file names them."""

from __future__ import annotations

import functools
import os
import platform
import subprocess
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
CODE = ("mavtwin", "sim_vehicles", "scripts", "benchmarks", "pyproject.toml")
"""What makes a result: a change here is a change to the code that made it."""


@functools.lru_cache(maxsize=1)
def commit() -> str:
    """The checkout's commit, with "+changes" where the code differs from it (``CODE``: a
    result file being written, runs.jsonl among them, is no change to what made it);
    "unknown" outside a git checkout (an installed package)."""
    try:
        head = subprocess.run(["git", "-C", str(ROOT), "rev-parse", "--short=12", "HEAD"], capture_output=True, text=True,
                              timeout=10).stdout.strip()
        dirty = subprocess.run(["git", "-C", str(ROOT), "status", "--porcelain", "--untracked-files=no", "--", *CODE],
                               capture_output=True, text=True, timeout=10).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return "unknown"
    return (head + ("+changes" if dirty else "")) if head else "unknown"


@functools.lru_cache(maxsize=1)
def cpu() -> str:
    """The CPU's model name and the cores this process may use."""
    name = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.lower().startswith("model name"):
                name = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
    return f"{name}, {cores} cores"


def stamp() -> dict:
    return {"commit": commit(), "cpu": cpu()}


def line() -> str:
    """One sentence for a results page."""
    s = stamp()
    return f"Made by commit `{s['commit']}` on {s['cpu']}."
