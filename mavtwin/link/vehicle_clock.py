"""A free-running vehicle's own clock, read between its messages (sans-IO: wall time in).

Free-running, a SITL vehicle may run at any speedup, and a real one at 1. The session's timers
(GCS heartbeat, retries) run on the vehicle's time, so a 20x SITL hears 1 Hz of its own time
like a real vehicle would (its GCS failsafe counts vehicle seconds), and traffic per slot does
not depend on the speedup. The clock is the newest time_boot_ms heard plus the wall time since,
never faster than the wall: a vehicle that goes silent is then flagged lost after 3 heartbeat
periods of wall time at any speedup, not after 150 ms at 20x. Before the first time_boot_ms
(the first heartbeat carries none) it is the wall time since the link opened.

``lead`` is the other reading: the vehicle's time extrapolated at its measured speedup. A
set-point stream that must never lapse in the vehicle's time (PX4's COM_OF_LOSS_T) runs on it.
"""

from __future__ import annotations


class VehicleClock:
    def __init__(self, wall_s: float) -> None:
        self._wall0 = wall_s
        self._heard: tuple[float, float] | None = None
        """(wall, vehicle) seconds at the newest time_boot_ms."""
        self._last = 0.0
        self._first: tuple[float, float] | None = None
        """(wall, vehicle) at the first time_boot_ms since the vehicle (re)started."""

    def heard(self, wall_s: float, time_boot_ms: int) -> None:
        """The vehicle's newest time_boot_ms (negative: none yet)."""
        if time_boot_ms < 0:
            return
        t = time_boot_ms / 1000.0
        if self._heard is None or t != self._heard[1]:
            if self._heard is not None and t < self._heard[1] - 1.0:  # it restarted: its time began again
                self._last = t
                self._first = None
            self._heard = (wall_s, t)
            if self._first is None:
                self._first = (wall_s, t)

    @property
    def rate(self) -> float:
        """Vehicle seconds per wall second, measured since the first sample (1 until 0.2 s of the
        vehicle's time has passed); never below 1: streaming early is safe, late is not."""
        if self._first is None or self._heard is None:
            return 1.0
        dv, dw = self._heard[1] - self._first[1], self._heard[0] - self._first[0]
        return min(1000.0, max(1.0, dv / dw)) if dv >= 0.2 and dw > 0 else 1.0

    def lead(self, wall_s: float) -> float:
        """The vehicle's time now, extrapolated at its measured speedup."""
        if self._heard is None:
            return wall_s - self._wall0
        w, v = self._heard
        return v + self.rate * max(0.0, wall_s - w)

    def now(self, wall_s: float) -> float:
        if self._heard is None:
            t = wall_s - self._wall0
        else:
            w, v = self._heard
            t = v + max(0.0, wall_s - w)
        self._last = max(self._last, t)  # monotonic: a new sample may lag the extrapolation
        return self._last
