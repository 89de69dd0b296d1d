"""How an autopilot's position controller answers a velocity set-point: pure functions.

Two stages, as both ArduCopter and PX4 fly it:
1. a kinematic shaper moves a *commanded* velocity toward the target with bounded
   acceleration and bounded jerk (ArduCopter's guided mode: WPNAV_ACCEL / WPNAV_ACCEL_Z and
   PSC_JERK_XY / PSC_JERK_Z; PX4: MPC_ACC_HOR / MPC_ACC_UP_MAX and MPC_JERK_AUTO). It slows its
   acceleration in time to arrive without overshoot (the largest acceleration ``a`` allowed at
   a velocity error ``e`` obeys a^2 <= 2 J e);
2. the airframe follows the commanded velocity with a first-order lag (attitude and thrust
   response: ``lag_s``), which is what makes a real vehicle overshoot a stop.

No closed form exists for the pair, so it is integrated in substeps of at most ``SUBSTEP_S``
(the lag exactly, the shaper by constant jerk over each substep). A vehicle at rest in its
command (no error, no acceleration, no lag left) moves in closed form for any ``dt``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

SUBSTEP_S = 0.02
SETTLED = 1e-4  # m/s: below this the lag is over and the state snaps to its command


@dataclass(frozen=True, slots=True)
class Response:
    accel_xy: float = 2.5
    """Shaper's horizontal acceleration bound, m/s^2."""
    accel_z: float = 1.0
    """Shaper's vertical acceleration bound, m/s^2."""
    jerk_xy: float = 5.0
    """Shaper's horizontal jerk bound, m/s^3."""
    jerk_z: float = 5.0
    lag_s: float = 0.2
    """Time constant of the airframe behind the commanded velocity, s."""


def for_flavour(p, px4: bool) -> Response:
    """The response a parameter table (``params.ParamTable``) describes, in its flavour's names."""
    if px4:
        return Response(p["MPC_ACC_HOR"], p["MPC_ACC_UP_MAX"], p["MPC_JERK_AUTO"], p["MPC_JERK_AUTO"], 1.0 / p["MPC_XY_VEL_P_ACC"])
    return Response(p["WPNAV_ACCEL"] / 100.0, p["WPNAV_ACCEL_Z"] / 100.0, p["PSC_JERK_XY"], p["PSC_JERK_Z"], p["ATC_INPUT_TC"])


def as_params(r: Response, px4: bool) -> dict[str, float]:
    """``for_flavour``'s inverse: the parameter values that describe ``r``."""
    if px4:
        return {"MPC_ACC_HOR": r.accel_xy, "MPC_ACC_UP_MAX": r.accel_z, "MPC_JERK_AUTO": r.jerk_xy, "MPC_XY_VEL_P_ACC": 1.0 / r.lag_s}
    return {"WPNAV_ACCEL": 100.0 * r.accel_xy, "WPNAV_ACCEL_Z": 100.0 * r.accel_z, "PSC_JERK_XY": r.jerk_xy,
            "PSC_JERK_Z": r.jerk_z, "ATC_INPUT_TC": r.lag_s}


def sqrt_controller(err: float, gain: float, accel: float) -> float:
    """Velocity toward a position ``err`` away: linear (``gain``, 1/s) near it, and beyond, the
    speed from which ``accel`` stops the vehicle on it, so a position target is reached without
    overshoot (the law of ArduPilot's and PX4's position loops)."""
    lin = accel / (gain * gain)
    if abs(err) <= lin:
        return gain * err
    return math.copysign(math.sqrt(2.0 * accel * (abs(err) - lin / 2.0)), err)


def lost_time_s(a_max: float, j_max: float, lag_s: float, speed: float) -> float:
    """Time a vehicle starting from rest lags behind one flying ``speed`` from the start, once
    it flies it: half the shaper's S-curve rise time, plus the lag. (Distance lost: speed x this.)"""
    rise = speed / a_max + a_max / j_max if speed >= a_max * a_max / j_max else 2.0 * math.sqrt(speed / j_max)
    return rise / 2.0 + lag_s


def _shape_xy(cv: tuple[float, float], ca: tuple[float, float], t: tuple[float, float], a_max: float, j_max: float, h: float):
    """One substep of the 2-D shaper: (commanded velocity, its acceleration) after ``h``."""
    ex, ey = t[0] - cv[0], t[1] - cv[1]
    e = math.sqrt(ex * ex + ey * ey)
    if e <= j_max * h * h and math.hypot(*ca) <= j_max * h:
        return t, (0.0, 0.0)  # within one substep's reach: arrive
    allow = min(a_max, math.sqrt(2.0 * j_max * e)) if e > 0 else 0.0
    wx, wy = (ex / e * allow, ey / e * allow) if e > 0 else (0.0, 0.0)
    dx, dy = wx - ca[0], wy - ca[1]
    d = math.sqrt(dx * dx + dy * dy)
    lim = j_max * h
    if d > lim:
        dx, dy = dx * lim / d, dy * lim / d
    ax, ay = ca[0] + dx, ca[1] + dy
    nx, ny = cv[0] + 0.5 * (ca[0] + ax) * h, cv[1] + 0.5 * (ca[1] + ay) * h
    if (t[0] - nx) * ex + (t[1] - ny) * ey < 0.0:  # passed the target: stop on it
        return t, (0.0, 0.0)
    return (nx, ny), (ax, ay)


def _shape_1d(cv: float, ca: float, t: float, a_max: float, j_max: float, h: float) -> tuple[float, float]:
    (v, _), (a, _) = _shape_xy((cv, 0.0), (ca, 0.0), (t, 0.0), a_max, j_max, h)
    return v, a


def settled(v: tuple[float, float, float], cv: tuple[float, float, float], ca: tuple[float, float, float],
            t: tuple[float, float, float]) -> bool:
    """No shaping and no lag left: the vehicle flies its target velocity exactly."""
    return (cv == t and ca == (0.0, 0.0, 0.0)
            and abs(v[0] - cv[0]) < SETTLED and abs(v[1] - cv[1]) < SETTLED and abs(v[2] - cv[2]) < SETTLED)


def advance(pos, v, cv, ca, t, r: Response, dt: float):
    """(position, velocity, commanded velocity, its acceleration, airframe acceleration) after
    ``dt`` s toward the constant target velocity ``t`` (NED, m and m/s)."""
    if settled(v, cv, ca, t):
        return (pos[0] + t[0] * dt, pos[1] + t[1] * dt, pos[2] + t[2] * dt), t, t, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0)
    n = max(1, math.ceil(dt / SUBSTEP_S - 1e-9))
    h = dt / n
    k = 1.0 - math.exp(-h / r.lag_s) if r.lag_s > 0 else 1.0
    x, y, z = pos
    vx, vy, vz = v
    (cx, cy), (cax, cay) = (cv[0], cv[1]), (ca[0], ca[1])
    cz, caz = cv[2], ca[2]
    ax = ay = az = 0.0
    for _ in range(n):
        (cx, cy), (cax, cay) = _shape_xy((cx, cy), (cax, cay), (t[0], t[1]), r.accel_xy, r.jerk_xy, h)
        cz, caz = _shape_1d(cz, caz, t[2], r.accel_z, r.jerk_z, h)
        nvx, nvy, nvz = vx + (cx - vx) * k, vy + (cy - vy) * k, vz + (cz - vz) * k
        ax, ay, az = (nvx - vx) / h, (nvy - vy) / h, (nvz - vz) / h
        x, y, z = x + 0.5 * (vx + nvx) * h, y + 0.5 * (vy + nvy) * h, z + 0.5 * (vz + nvz) * h
        vx, vy, vz = nvx, nvy, nvz
    if settled((vx, vy, vz), (cx, cy, cz), (cax, cay, caz), t) or max(abs(vx - cx), abs(vy - cy), abs(vz - cz)) < SETTLED:
        vx, vy, vz = cx, cy, cz
    return (x, y, z), (vx, vy, vz), (cx, cy, cz), (cax, cay, caz), (ax, ay, az)
