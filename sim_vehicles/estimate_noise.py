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
_TWO_PI = 2.0 * math.pi
_KEEP = math.exp(-STEP_US / 1e6 / TAU_S)
_SCALE = math.sqrt(1.0 - _KEEP * _KEEP)


class EstimateNoise:
    """The estimate's error (vn, ve, vd in m/s, heading in rad): first-order Gauss-Markov with
    a 2 s time constant, so it wanders as an EKF's does. A real estimate is never exactly 0,
    so MAVLink 2 trims no trailing bytes."""

    def __init__(self, seed: str) -> None:
        self.rng = random.Random(seed)
        """This process's draws, and nothing else's."""
        self._hist: deque[list[float]] = deque(maxlen=KEEP)
        self._step = -1

    def _four(self) -> tuple[float, float, float, float]:
        """Four standard normal draws: ``random.gauss``'s own steps (Box-Muller, a pair at a
        time from two uniforms), written out. This process's draws come four at a time, so
        gauss never holds a spare between them, and the values are gauss's to the bit."""
        u = self.rng.random
        a, r1 = u() * _TWO_PI, math.sqrt(-2.0 * math.log(1.0 - u()))
        b, r2 = u() * _TWO_PI, math.sqrt(-2.0 * math.log(1.0 - u()))
        return (0.0 + math.cos(a) * r1 * 1.0, 0.0 + math.sin(a) * r1 * 1.0,
                0.0 + math.cos(b) * r2 * 1.0, 0.0 + math.sin(b) * r2 * 1.0)

    def at(self, now_us: int, sigma: float) -> list[float]:
        """The error at ``now_us``; ``sigma`` (SIM_VEL_NOISE) sets the velocities' spread."""
        step = now_us // STEP_US
        if step > self._step:
            hist = self._hist
            if self._step < 0:  # the first reading: the stationary spread
                g = self._four()
                hist.append([sigma * g[0], sigma * g[1], sigma * g[2], HEADING_SIGMA_RAD * g[3]])
                self._step = 0
            keep, sv, sh = _KEEP, sigma * _SCALE, HEADING_SIGMA_RAD * _SCALE
            for _ in range(step - self._step):
                a, b, c, d = hist[-1]
                g = self._four()
                hist.append([a * keep + sv * g[0], b * keep + sv * g[1], c * keep + sv * g[2], d * keep + sh * g[3]])
            self._step = step
        # a preview may have read further ahead: the value of this step, not the newest
        back = min(self._step - step, len(self._hist) - 1)
        return self._hist[-1 - back]


def gps_error(seed: str, now_us: int, sigma: float) -> tuple[float, float]:
    """The GPS fix's error (north, east, m) at ``now_us``: drawn from the instant alone."""
    rng = random.Random(f"{seed}:gps:{now_us}")
    return rng.gauss(0.0, sigma), rng.gauss(0.0, sigma)
