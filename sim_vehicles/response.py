"""How an autopilot's position controller answers a velocity set-point: pure functions.

Two stages, as both ArduCopter and PX4 fly it:
1. a kinematic shaper moves a *commanded* velocity toward the target with bounded
   acceleration and bounded jerk (ArduCopter's guided mode: WPNAV_ACCEL / WPNAV_ACCEL_Z and
   PSC_JERK_XY / PSC_JERK_Z; PX4: MPC_ACC_HOR / MPC_ACC_UP_MAX and MPC_JERK_AUTO). It slows its
   acceleration in time to arrive without overshoot (the largest acceleration ``a`` allowed at
   a velocity error ``e`` obeys a^2 <= 2 J e);
2. the airframe follows the commanded velocity through its velocity loop: a gain of 1/``lag_s``
   (attitude and thrust response; alone, a first-order lag, which is what makes a real vehicle
   overshoot a stop), an ``integral`` term, and the air's ``drag`` (1/s) acting against it.
   ArduCopter SITL's loop holds the command with no visible error (drag and integral 0). PX4
   SITL's SIH airframe is dragged (SIH_KDV / SIH_MASS): its PI loop (MPC_XY_VEL_P_ACC,
   MPC_XY_VEL_I_ACC) reaches 70 % of a set-point fast and the rest slowly, as SITL does.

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
    """Time constant of the airframe behind the commanded velocity, s (its loop gain's inverse)."""
    drag: float = 0.0
    """Horizontal drag per unit mass, 1/s: acceleration -drag x velocity."""
    integral: float = 0.0
    """Horizontal integral gain of the velocity loop, 1/s^2."""
    lag_z_s: float = 0.2
    """The same lag, vertically: the vertical velocity loop's gain's inverse, s."""


def for_flavour(p, px4: bool) -> Response:
    """The response a parameter table (``params.ParamTable``) describes, in its flavour's names."""
    if px4:
        return Response(p["MPC_ACC_HOR"], p["MPC_ACC_UP_MAX"], p["MPC_JERK_AUTO"], p["MPC_JERK_AUTO"], 1.0 / p["MPC_XY_VEL_P_ACC"],
                        p["SIH_KDV"] / p["SIH_MASS"], p["MPC_XY_VEL_I_ACC"], 1.0 / p["MPC_Z_VEL_P_ACC"])
    return Response(p["WPNAV_ACCEL"] / 100.0, p["WPNAV_ACCEL_Z"] / 100.0, p["PSC_JERK_XY"], p["PSC_JERK_Z"], p["ATC_INPUT_TC"],
                    lag_z_s=1.0 / p["PSC_VELZ_P"])


def as_params(r: Response, px4: bool) -> dict[str, float]:
    """``for_flavour``'s inverse: the parameter values that describe ``r``."""
    if px4:  # the drag is fitted as SIH_KDV, at SIH's default mass of 1 kg
        return {"MPC_ACC_HOR": r.accel_xy, "MPC_ACC_UP_MAX": r.accel_z, "MPC_JERK_AUTO": r.jerk_xy, "MPC_XY_VEL_P_ACC": 1.0 / r.lag_s,
                "MPC_XY_VEL_I_ACC": r.integral, "SIH_KDV": r.drag, "SIH_MASS": 1.0, "MPC_Z_VEL_P_ACC": 1.0 / r.lag_z_s}
    return {"WPNAV_ACCEL": 100.0 * r.accel_xy, "WPNAV_ACCEL_Z": 100.0 * r.accel_z, "PSC_JERK_XY": r.jerk_xy,
            "PSC_JERK_Z": r.jerk_z, "ATC_INPUT_TC": r.lag_s, "PSC_VELZ_P": 1.0 / r.lag_z_s}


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
    it flies it: half a symmetric S-curve's rise time, plus the lag (distance lost: speed x this).
    The shaper eases in by its jerk and out by the stopping law, so this is within 1 % of it."""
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


def steady(t: tuple[float, float, float], r: Response) -> tuple[float, float, float]:
    """The velocity the loop holds at a constant command ``t``: ``t`` itself where an integral
    term removes the drag's error, else the drag's share short of it."""
    if r.integral > 0 or r.drag == 0:
        return t
    k = 1.0 / (1.0 + r.drag * r.lag_s)
    return t[0] * k, t[1] * k, t[2]


def _held(t, r: Response) -> tuple[float, float]:
    """The integrator that holds ``t`` against the drag (zero without one)."""
    return (r.drag * t[0] / r.integral, r.drag * t[1] / r.integral) if r.integral > 0 else (0.0, 0.0)


def settled(v, cv, ca, t, i, r: Response) -> bool:
    """No shaping and no loop transient left: the vehicle flies its steady velocity exactly."""
    if cv != t or ca != (0.0, 0.0, 0.0):
        return False
    vs, hi = steady(t, r), _held(t, r)
    return (abs(v[0] - vs[0]) < SETTLED and abs(v[1] - vs[1]) < SETTLED and abs(v[2] - vs[2]) < SETTLED
            and abs(i[0] - hi[0]) < SETTLED and abs(i[1] - hi[1]) < SETTLED)


def advance(pos, v, cv, ca, t, r: Response, dt: float, i=(0.0, 0.0)):
    """(position, velocity, commanded velocity, its acceleration, airframe acceleration, the
    loop's integrator) after ``dt`` s toward the constant target velocity ``t`` (NED, m and m/s)."""
    if settled(v, cv, ca, t, i, r):
        vs = steady(t, r)
        return (pos[0] + vs[0] * dt, pos[1] + vs[1] * dt, pos[2] + vs[2] * dt), vs, t, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), _held(t, r)
    n = max(1, math.ceil(dt / SUBSTEP_S - 1e-9))
    h = dt / n
    gain = 1.0 / r.lag_s if r.lag_s > 0 else math.inf
    # over a substep the loop moves the velocity toward u = (P cv + I i) / (P + drag) at rate P + drag: exact for a constant i
    k = 1.0 - math.exp(-(gain + r.drag) * h) if r.lag_s > 0 else 1.0
    kz = 1.0 - math.exp(-h / r.lag_z_s) if r.lag_z_s > 0 else 1.0
    share = gain / (gain + r.drag) if r.lag_s > 0 else 1.0
    ig = r.integral / (gain + r.drag) if r.lag_s > 0 else 0.0
    x, y, z = pos
    vx, vy, vz = v
    ix, iy = i
    (cx, cy), (cax, cay) = (cv[0], cv[1]), (ca[0], ca[1])
    cz, caz = cv[2], ca[2]
    tx, ty, tz = t
    a_xy, lim = r.accel_xy, r.jerk_xy * h
    reach = lim * h
    # the loop reads locals only (attribute and module lookups were a third of its time), to the bit
    jerk_xy, accel_z, jerk_z, integral = r.jerk_xy, r.accel_z, r.jerk_z, r.integral
    sqrt, hypot, shape_1d = math.sqrt, math.hypot, _shape_1d
    for _ in range(n):
        # _shape_xy inlined, to the bit (256 vehicles in lockstep spend most of a slot here)
        ex, ey = tx - cx, ty - cy
        e = sqrt(ex * ex + ey * ey)
        if e <= reach and hypot(cax, cay) <= lim:
            cx, cy, cax, cay = tx, ty, 0.0, 0.0
        else:
            allow = min(a_xy, sqrt(2.0 * jerk_xy * e)) if e > 0 else 0.0
            dx, dy = (ex / e * allow - cax, ey / e * allow - cay) if e > 0 else (0.0 - cax, 0.0 - cay)
            d = sqrt(dx * dx + dy * dy)
            if d > lim:
                dx, dy = dx * lim / d, dy * lim / d
            nax, nay = cax + dx, cay + dy
            nx, ny = cx + 0.5 * (cax + nax) * h, cy + 0.5 * (cay + nay) * h
            if (tx - nx) * ex + (ty - ny) * ey < 0.0:  # passed the target: stop on it
                cx, cy, cax, cay = tx, ty, 0.0, 0.0
            else:
                cx, cy, cax, cay = nx, ny, nax, nay
        if cz != tz or caz != 0.0:
            cz, caz = shape_1d(cz, caz, tz, accel_z, jerk_z, h)
        else:
            cz, caz = tz, 0.0
        if integral > 0:
            ix, iy = ix + (cx - vx) * h, iy + (cy - vy) * h
        nvx, nvy = vx + (share * cx + ig * ix - vx) * k, vy + (share * cy + ig * iy - vy) * k
        nvz = vz + (cz - vz) * kz
        x, y, z = x + 0.5 * (vx + nvx) * h, y + 0.5 * (vy + nvy) * h, z + 0.5 * (vz + nvz) * h
        vx, vy, vz, ovx, ovy, ovz = nvx, nvy, nvz, vx, vy, vz
    ax, ay, az = (vx - ovx) / h, (vy - ovy) / h, (vz - ovz) / h  # the last substep's acceleration (n >= 1)
    c = (cx, cy, cz)
    vs, hi = steady(c, r), _held(c, r)
    if (c == t and (cax, cay, caz) == (0.0, 0.0, 0.0) and max(abs(vx - vs[0]), abs(vy - vs[1]), abs(vz - vs[2])) < SETTLED
            and abs(ix - hi[0]) < SETTLED and abs(iy - hi[1]) < SETTLED):
        (vx, vy, vz), (ix, iy) = vs, hi
    return (x, y, z), (vx, vy, vz), c, (cax, cay, caz), (ax, ay, az), (ix, iy)
