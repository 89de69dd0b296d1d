"""What a simulated estimate adds to the truth: its velocity and heading error, and the GPS
fix's error. Both are functions of vehicle time alone, never of who asks or how often: a
second ground station asking for more telemetry must not change what the first one is told
(nor, through its set-points, how the vehicle flies)."""

from __future__ import annotations

import math
import random
from collections import deque

STEP_US = 100_000
"""The error process steps on this fixed grid of vehicle time, one draw per step."""
KEEP = 256
"""Steps kept (25.6 s): a preview reads at most one span ahead."""
TAU_S = 2.0
HEADING_SIGMA_RAD = math.radians(0.5)


class EstimateNoise:
    """The estimate's error (vn, ve, vd in m/s, heading in rad): first-order Gauss-Markov with
    a 2 s time constant, so it wanders as an EKF's does. A real estimate is never exactly 0,
    so MAVLink 2 trims no trailing bytes."""

    def __init__(self, seed: str) -> None:
        self.rng = random.Random(seed)
        """This process's draws, and nothing else's."""
        self._hist: deque[list[float]] = deque(maxlen=KEEP)
        self._step = -1

    def at(self, now_us: int, sigma: float) -> list[float]:
        """The error at ``now_us``; ``sigma`` (SIM_VEL_NOISE) sets the velocities' spread."""
        step = now_us // STEP_US
        if step > self._step:
            sizes = (sigma, sigma, sigma, HEADING_SIGMA_RAD)
            keep = math.exp(-STEP_US / 1e6 / TAU_S)
            scale = math.sqrt(1.0 - keep * keep)
            if self._step < 0:  # the first reading: the stationary spread
                self._hist.append([s * self.rng.gauss(0.0, 1.0) for s in sizes])
                self._step = 0
            for _ in range(step - self._step):
                self._hist.append([n * keep + s * scale * self.rng.gauss(0.0, 1.0) for n, s in zip(self._hist[-1], sizes)])
            self._step = step
        # a preview may have read further ahead: the value of this step, not the newest
        back = min(self._step - step, len(self._hist) - 1)
        return self._hist[-1 - back]


def gps_error(seed: str, now_us: int, sigma: float) -> tuple[float, float]:
    """The GPS fix's error (north, east, m) at ``now_us``: drawn from the instant alone."""
    rng = random.Random(f"{seed}:gps:{now_us}")
    return rng.gauss(0.0, sigma), rng.gauss(0.0, sigma)
