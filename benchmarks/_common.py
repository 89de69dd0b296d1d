"""Shared helpers for the benchmarks."""

from __future__ import annotations

import os
import statistics

from mavtwin.twin.launch import HOST, FleetProcess

__all__ = ["HOST", "launch_fleet", "median"]


def launch_fleet(count: int, *extra: str, core: int | None = None) -> FleetProcess:
    """A fleet process, optionally pinned to one CPU core."""
    pre = (lambda: os.sched_setaffinity(0, {core})) if core is not None else None
    return FleetProcess(count, *extra, preexec_fn=pre)


def median(xs):
    return statistics.median(xs)
