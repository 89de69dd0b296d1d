"""When each vehicle's newest set-point goes out again (sans-IO: times in, indices out).

PX4 leaves OFFBOARD when set-points stop for COM_OF_LOSS_T, so a session whose
``setpoint_period`` is set has its newest set-point resent every period of its vehicle's
time: lockstep time, or the vehicle's clock extrapolated at its speedup. ArduPilot sessions
(period None) take one set-point per slot and are never resent.
"""

from __future__ import annotations

import math


class SetpointStream:
    def __init__(self, n: int) -> None:
        self.sent = [-math.inf] * n
        """When each vehicle's set-point last went out, in its time."""

    def due(self, periods: list[float | None], times: list[float], fresh: bool = False) -> list[int]:
        """The vehicles whose set-point is due again at ``times`` (each in its vehicle's time).
        ``fresh``: new set-points just went out; their periods start now, and none is due."""
        out = []
        for i, (period, t) in enumerate(zip(periods, times)):
            if period is None:
                continue
            if fresh:
                self.sent[i] = t
            elif t - self.sent[i] >= period - 1e-6:
                out.append(i)
        return out

    def resent(self, i: int, t: float) -> None:
        self.sent[i] = t

    @staticmethod
    def wall_wait(periods: list[float | None], rates: list[float], ceiling_s: float = 0.05) -> float:
        """Free-running: how long to sleep before the next check, in wall seconds (half a period
        at each vehicle's speedup, 2 ms at least)."""
        waits = [p / r / 2 for p, r in zip(periods, rates) if p is not None]
        return max(0.002, min([ceiling_s, *waits]))
