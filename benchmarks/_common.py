"""Shared helpers for the benchmarks."""

from __future__ import annotations

import os
import statistics

from mavtwin.twin.launch import HOST, FleetProcess

__all__ = ["HOST", "launch_fleet", "median"]


QUICK_BOOT = "SIM_EKF_ORIGIN_S=1,SIM_PREARM_S=2,SIM_LOCAL_POS_S=1"
"""The benchmarks measure vehicles in steady state: without this a vehicle sends no position
stream for ArduCopter's 20 s until a position estimate, which a 10 s window would count as
loss (a window that began before it counted 2 of 3 streams)."""


def launch_fleet(count: int, *extra: str, core: int | None = None) -> FleetProcess:
    """A fleet process booting quickly, optionally pinned to one CPU core."""
    pre = (lambda: os.sched_setaffinity(0, {core})) if core is not None else None
    return FleetProcess(count, "--param", QUICK_BOOT, *extra, preexec_fn=pre)


def median(xs):
    return statistics.median(xs)


def cpu_s() -> float:
    """User and system CPU of this process, all its threads, in seconds."""
    t = os.times()
    return t.user + t.system


def children_cpu_s(name: str) -> float:
    """User and system CPU, in seconds, of this process's running children whose command line
    holds ``name`` (Linux /proc): the simulator a training run launched."""
    tick, total = os.sysconf("SC_CLK_TCK"), 0.0
    for task in os.listdir("/proc/self/task"):
        with open(f"/proc/self/task/{task}/children") as f:
            kids = f.read().split()
        for pid in kids:
            try:
                with open(f"/proc/{pid}/cmdline", "rb") as f:
                    if name.encode() not in f.read():
                        continue
                with open(f"/proc/{pid}/stat") as f:
                    fields = f.read().rsplit(")", 1)[1].split()
            except OSError:
                continue  # gone meanwhile
            total += (int(fields[11]) + int(fields[12])) / tick
    return total
