"""The fence the twin sets on each physical vehicle, and the guard that keeps every set-point
inside it. Pure functions.

The autopilots' fences are a circle about home and a ceiling (both ArduPilot's FENCE_* and
PX4's GF_* parameters), so the area, a rectangle, is covered by the circle through its
farthest corner from the hangar (every vehicle's home), plus a margin for the overshoot of
the vehicle's response; the ceiling is the flight height plus a margin. The guard scales a
velocity set-point down so that a slot flown at it ends inside the fence less the margin:
the twin never asks for a position the autopilot would have to refuse.
"""

from __future__ import annotations

import math

from mavtwin.model.scenario import Scenario

MARGIN_M = 20.0
"""Room past the area's farthest corner before the autopilot's fence (the response overshoots)."""
CEILING_MARGIN_M = 10.0
ARDUPILOT_MIN = (30.0, 10.0)
"""ArduCopter's smallest FENCE_RADIUS and FENCE_ALT_MAX."""


def fence_for(sc: Scenario, margin_m: float = MARGIN_M) -> tuple[float, float]:
    """(radius m about the hangar, ceiling m above it) for the scenario's area and height."""
    return max(sc.far_corner_m + margin_m, ARDUPILOT_MIN[0]), max(sc.uavs.height_m + CEILING_MARGIN_M, ARDUPILOT_MIN[1])


def guard(ned: tuple[float, float, float], v: tuple[float, float, float], tau_s: float, radius_m: float,
          margin_m: float = MARGIN_M) -> tuple[tuple[float, float, float], bool]:
    """The velocity set-point, scaled so that ``tau_s`` at it from ``ned`` ends within
    ``radius_m - margin_m`` of home (toward home always passes); and whether it was scaled."""
    r = radius_m - margin_m
    n, e = ned[0] + v[0] * tau_s, ned[1] + v[1] * tau_s
    if math.hypot(n, e) <= r:
        return v, False
    # the largest share s in [0, 1] of the step that stays inside: |p + s d| = r
    dn, de = v[0] * tau_s, v[1] * tau_s
    a, b, c = dn * dn + de * de, 2 * (ned[0] * dn + ned[1] * de), ned[0] ** 2 + ned[1] ** 2 - r * r
    if c >= 0:  # already at or past the guard's edge: only inward motion
        s = 0.0 if b >= 0 else min(1.0, -b / a)
    else:
        s = (-b + math.sqrt(b * b - 4 * a * c)) / (2 * a)
    return (v[0] * s, v[1] * s, v[2]), True
