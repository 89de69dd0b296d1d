"""An asyncio loop that polls its sockets for a moment before it sleeps, for lockstep.

In lockstep each side waits on the other: the twin for the vehicles' telemetry, the
simulator for the twin's next set-points, and the answer comes within a millisecond. Slept
in epoll, that wait puts the core to sleep. On a virtual machine whose idle vCPU halts
(cpuidle ``haltpoll``), the Python that ran right after such a wait was 3-4x slower than the
same code hot: the twin's heading rule took 37 us after a wait, then 12 us. Polling for up
to ``spin_us`` first keeps the core awake. Each poll yields the CPU (``sched_yield``), so a
process that shares the core still runs: with two lockstep pairs on two cores, both went
faster than without the spin. Past ``spin_us`` the loop sleeps as usual, so an idle fleet
costs nothing. Measured in docs/simulator.md ("Waiting in lockstep").
"""

from __future__ import annotations

import asyncio
import os
import selectors
import time

from .errors import BadValue

LOCKSTEP_SPIN_US = 1000
"""The default poll before sleeping, in lockstep: an answer takes 0.5-1 ms here."""
MAX_SPIN_US = 100_000

_yield = getattr(os, "sched_yield", lambda: None)


def check_spin_us(spin_us: int) -> int:
    if isinstance(spin_us, bool) or not isinstance(spin_us, int) or not 0 <= spin_us <= MAX_SPIN_US:
        raise BadValue(f"spin_us must be a whole number of microseconds in [0, {MAX_SPIN_US}], got {spin_us!r}")
    return spin_us


def default_spin_us() -> int:
    """``LOCKSTEP_SPIN_US``, or ``MAVTWIN_SPIN_US`` where set (0 turns the poll off): one knob
    for both programs, since the twin launches the simulator."""
    raw = os.environ.get("MAVTWIN_SPIN_US")
    if raw is None:
        return LOCKSTEP_SPIN_US
    if not raw.isdigit():
        raise BadValue(f"MAVTWIN_SPIN_US={raw!r}: must be a whole number of microseconds in [0, {MAX_SPIN_US}]")
    return check_spin_us(int(raw))


class SpinSelector(selectors.DefaultSelector):
    """``select(timeout)`` polls (timeout 0) for up to ``spin_us``, then blocks for the rest."""

    def __init__(self, spin_us: int) -> None:
        super().__init__()
        self._spin_s = check_spin_us(spin_us) / 1e6

    def select(self, timeout: float | None = None):
        poll = super().select
        if timeout is not None and timeout <= 0 or not self._spin_s:
            return poll(timeout)
        spin = self._spin_s if timeout is None else min(self._spin_s, timeout)
        end = time.perf_counter() + spin
        while True:
            ready = poll(0)
            if ready or time.perf_counter() >= end:
                break
            _yield()
        if ready or (timeout is not None and timeout <= spin):
            return ready
        return poll(None if timeout is None else timeout - spin)


def new_loop(spin_us: int) -> asyncio.AbstractEventLoop:
    """An event loop that polls for ``spin_us`` before each sleep (0: asyncio's own loop)."""
    if check_spin_us(spin_us) == 0:
        return asyncio.new_event_loop()
    return asyncio.SelectorEventLoop(SpinSelector(spin_us))
