"""The position laws an autopilot flies toward a position target: the commanded velocity from
the error, pure functions. The response (``response``) then shapes and lags that command.

Both flavours climb and descend by one law (``law_z``). Horizontally they differ where it
shows on the wire: toward a GUIDED position target (the twin's homing) the px4 flavour flies
the square-root law led by its lag (``law_xy``), and ArduCopter 4.5.2 SITL brakes late and
hard, passes home at about 1.2 m/s, stops 0.49 m beyond it and creeps back
(``law_xy_ardupilot``), so a twin that ends homing within 1 m and below 0.3 m/s ends it at
that overshoot's turn, as it does with the autopilot. Holds (a lapsed set-point's stopping
point, the takeoff's column, LAND, RTL) stop on their point in both flavours (``law_xy``).
"""

from __future__ import annotations

import math

from . import kinematics as kin
from . import response

GAIN = 1.0
"""1/s: position error -> velocity near the target (``law_xy``)."""
XY_LAW_ACCEL = 0.5
"""The horizontal law's share of the shaper's acceleration: room for its jerk, so it stops on
the target (also where a lapsed set-point's braking ends)."""
Z_LAW_ACCEL, Z_GAIN = 0.6, 2.0
"""The vertical law's share of the shaper's acceleration (no lead for the lag) and its gain
near the target, 1/s: fitted to ArduCopter 4.5.2 SITL's takeoff to 5 m (position at 10 Hz:
7.8 cm RMS), which brakes later and harder than the horizontal law, and arrives without the
creep of a gain of 1."""
AC_LAW_ACCEL, AC_OVERSHOOT_M, AC_LEAD, AC_RETURN_GAIN = 0.82, 0.5, 1.5, 0.4
"""ArduCopter's approach: the braking acceleration as a share of the shaper's (2.1 m/s² at
WPNAV_ACCEL 255.4), the point beyond the target it brakes to, its lead for the lag (in lags),
and the gain, 1/s, of its creep back: fitted to ArduCopter 4.5.2 SITL's homing at 4 Hz (its
position within 0.11 m of SITL's over the last 2.5 s in, where the twin's homing decides;
its overshoot 0.50 against 0.49 m)."""
AC_NEAR_M, AC_APPROACH_MPS, AC_TURN_MPS = 2.0, 0.5, 0.05
"""Within ``AC_NEAR_M`` and slower than ``AC_APPROACH_MPS`` toward it, the vehicle creeps;
moving away faster than ``AC_TURN_MPS``, it is in its overshoot and brakes."""


def law_z(err: float, accel: float, lo: float, hi: float) -> float:
    """Vertical velocity toward an altitude ``err`` away: the stopping-aware square-root law."""
    return max(lo, min(hi, response.sqrt_controller(err, Z_GAIN, Z_LAW_ACCEL * accel)))


def law_xy(ex: float, ey: float, s: kin.State, r: response.Response, vmax: float) -> tuple[float, float]:
    """The same toward a horizontal offset, along it, at most ``vmax``, led by the lag (px4)."""
    ex, ey = ex - s.vx * r.lag_s, ey - s.vy * r.lag_s
    e = math.hypot(ex, ey)
    if e == 0.0:
        return 0.0, 0.0
    speed = min(vmax, response.sqrt_controller(e, GAIN, XY_LAW_ACCEL * r.accel_xy))
    return ex / e * speed, ey / e * speed


def law_xy_ardupilot(ex: float, ey: float, s: kin.State, r: response.Response, vmax: float) -> tuple[float, float]:
    """ArduCopter's: on the way in, the square-root law to a point ``AC_OVERSHOOT_M`` beyond
    the target; past it, braking to stop there; slow and near, a creep back."""
    e = math.hypot(ex, ey)
    if e == 0.0:
        return 0.0, 0.0
    ux, uy = ex / e, ey / e
    toward = s.vx * ux + s.vy * uy
    a = AC_LAW_ACCEL * r.accel_xy
    if toward < -AC_TURN_MPS and e < AC_OVERSHOOT_M + 0.5:  # past the target: brake to stop beyond it
        speed = math.sqrt(2.0 * a * max(0.0, AC_OVERSHOOT_M - e + AC_LEAD * toward * r.lag_s))
        return -ux * speed, -uy * speed
    if e > AC_NEAR_M or toward > AC_APPROACH_MPS:  # on the way in
        speed = min(vmax, math.sqrt(2.0 * a * max(0.0, e + AC_OVERSHOOT_M - AC_LEAD * toward * r.lag_s)))
        return ux * speed, uy * speed
    speed = AC_RETURN_GAIN * e
    return ux * speed, uy * speed


def law_xy_for(px4: bool):
    """The horizontal law of a flavour."""
    return law_xy if px4 else law_xy_ardupilot
