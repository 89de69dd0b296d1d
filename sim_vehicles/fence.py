"""The autopilot's own fence, as ArduCopter and PX4 configure it by parameters: a circle about
home and an altitude ceiling. Pure functions of the parameters and the vehicle's state.

- ArduPilot: ``FENCE_ENABLE``, ``FENCE_TYPE`` (bit 1: the ceiling ``FENCE_ALT_MAX``; bit 2:
  the circle ``FENCE_RADIUS``; the polygon's bit is not modelled), ``FENCE_ACTION`` (0 report
  only, 1 RTL, 2 land, 3 SmartRTL: RTL here, 4 brake: land here, 5 SmartRTL or land: land).
- PX4: ``GF_MAX_HOR_DIST`` and ``GF_MAX_VER_DIST`` (0: that side off), ``GF_ACTION`` (0 none,
  1 warning, 2 hold, 3 return, 4 terminate: land here, the simulator cuts no motors, 5 land).

A breach is checked where the flight's integration breaks (the caller's times and the
autopilot's events: at least once a slot in lockstep), and acted on once until the vehicle
is back inside.
"""

from __future__ import annotations

import math

from . import kinematics as kin
from .params import ParamTable

_ARDUPILOT_ACTION = {0: None, 1: "rtl", 2: "land", 3: "rtl", 4: "land", 5: "land"}
_PX4_ACTION = {0: None, 1: None, 2: "hold", 3: "rtl", 4: "land", 5: "land"}


def limits(p: ParamTable, px4: bool) -> tuple[float, float]:
    """(radius m, ceiling m above home) in force; inf where that side is off."""
    inf = math.inf
    if px4:
        r, z = p["GF_MAX_HOR_DIST"], p["GF_MAX_VER_DIST"]
        return (r if r > 0 else inf, z if z > 0 else inf)
    if p["FENCE_ENABLE"] < 1:
        return inf, inf
    kind = int(p["FENCE_TYPE"])
    return (p["FENCE_RADIUS"] if kind & 2 else inf, p["FENCE_ALT_MAX"] if kind & 1 else inf)


def breached(p: ParamTable, px4: bool, s: kin.State) -> str | None:
    """What the state breaches: "circle", "altitude", or None inside."""
    radius, ceiling = limits(p, px4)
    if math.hypot(s.x, s.y) > radius:
        return "circle"
    if -s.z > ceiling:
        return "altitude"
    return None


def action(p: ParamTable, px4: bool) -> str | None:
    """The behaviour a breach switches to ("rtl", "land", "hold"), or None: report only."""
    if px4:
        return _PX4_ACTION.get(int(p["GF_ACTION"]))
    return _ARDUPILOT_ACTION.get(int(p["FENCE_ACTION"]))


def text(kind: str, px4: bool) -> str:
    return "Geofence violated" if px4 else f"Fence Breach: {kind}"
