"""Point-mass kinematics: pure functions over an immutable state.

``step`` advances toward a constant target velocity under one of two laws:
- ``Limits``: bounded acceleration only. That motion has a closed form, exact for any
  ``dt``, so lockstep jumps straight to the next telemetry instant;
- ``response.Response``: the autopilot's position controller as each flavour flies it
  (jerk-limited shaping, then the airframe's lag), integrated in substeps while anything is
  still changing, in closed form once the vehicle flies its target.
Axes are local NED in metres (z down, so altitude is ``-z``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from . import response
from .response import Response


@dataclass(frozen=True, slots=True)
class State:
    x: float = 0.0
    y: float = 0.0
    z: float = 0.0
    vx: float = 0.0
    vy: float = 0.0
    vz: float = 0.0
    #: Last horizontal acceleration, for the attitude a real multirotor would show.
    ax: float = 0.0
    ay: float = 0.0
    #: The position controller's shaped command (velocity and its acceleration; ``Response`` only).
    cvx: float = 0.0
    cvy: float = 0.0
    cvz: float = 0.0
    cax: float = 0.0
    cay: float = 0.0
    caz: float = 0.0
    #: The velocity loop's integrator (``Response.integral``).
    ix: float = 0.0
    iy: float = 0.0


def at_rest(s: State) -> bool:
    """Nothing moving and nothing left to shape: a step toward a zero target leaves it as it is."""
    return not (s.vx or s.vy or s.vz or s.ax or s.ay or s.cvx or s.cvy or s.cvz or s.cax or s.cay or s.caz or s.ix or s.iy)


def tilt(s: State, yaw: float, g: float) -> tuple[float, float]:
    """(roll, pitch) a multirotor shows to make its horizontal acceleration, heading ``yaw``."""
    c, sn = math.cos(yaw), math.sin(yaw)
    fwd, right = s.ax * c + s.ay * sn, -s.ax * sn + s.ay * c
    return math.atan2(right, g), -math.atan2(fwd, g)


@dataclass(frozen=True, slots=True)
class Limits:
    accel_xy: float = 5.0
    """Horizontal acceleration bound, m/s^2."""
    accel_z: float = 3.0
    """Vertical acceleration bound, m/s^2."""


def _approach_xy(vx: float, vy: float, tx: float, ty: float, a: float, dt: float):
    """Move the horizontal velocity (vx, vy) toward (tx, ty) at acceleration ``a`` for ``dt``.

    Returns (dx, dy, new vx, new vy, ax, ay). Scalars, not vectors: this runs once per
    vehicle event, the simulator's innermost loop.
    """
    ddx, ddy = tx - vx, ty - vy
    gap = math.sqrt(ddx * ddx + ddy * ddy)
    if gap == 0.0:
        return vx * dt, vy * dt, vx, vy, 0.0, 0.0
    ux, uy = ddx / gap, ddy / gap
    t_reach = gap / a
    if dt >= t_reach:
        return (vx * t_reach + 0.5 * a * ux * t_reach**2 + tx * (dt - t_reach),
                vy * t_reach + 0.5 * a * uy * t_reach**2 + ty * (dt - t_reach), tx, ty, a * ux, a * uy)
    return vx * dt + 0.5 * a * ux * dt * dt, vy * dt + 0.5 * a * uy * dt * dt, vx + a * ux * dt, vy + a * uy * dt, a * ux, a * uy


def _approach_z(vz: float, tz: float, a: float, dt: float) -> tuple[float, float]:
    """The same along one axis: (dz, new vz)."""
    d = tz - vz
    gap = math.sqrt(d * d)
    if gap == 0.0:
        return vz * dt, vz
    u = d / gap
    t_reach = gap / a
    if dt >= t_reach:
        return vz * t_reach + 0.5 * a * u * t_reach**2 + tz * (dt - t_reach), tz
    return vz * dt + 0.5 * a * u * dt * dt, vz + a * u * dt


def step(s: State, v_target: tuple[float, float, float], limits: Limits | Response, dt: float) -> State:
    """Advance ``dt`` seconds toward a constant target velocity (vx, vy, vz) in NED.

    The ground (z = 0) is a floor: nothing sinks below it.
    """
    if dt <= 0.0:
        return s
    if isinstance(limits, Response):
        return _step_response(s, v_target, limits, dt)
    dx, dy, vx, vy, ax, ay = _approach_xy(s.vx, s.vy, v_target[0], v_target[1], limits.accel_xy, dt)
    dz, vz = _approach_z(s.vz, v_target[2], limits.accel_z, dt)
    z = s.z + dz
    if z > 0.0:
        z, vz = 0.0, min(vz, 0.0)
    return State(s.x + dx, s.y + dy, z, vx, vy, vz, ax, ay, vx, vy, vz)


def _step_response(s: State, t: tuple[float, float, float], r: Response, dt: float) -> State:
    (x, y, z), (vx, vy, vz), cv, ca, (ax, ay, _), (ix, iy) = response.advance(
        (s.x, s.y, s.z), (s.vx, s.vy, s.vz), (s.cvx, s.cvy, s.cvz), (s.cax, s.cay, s.caz), t, r, dt, (s.ix, s.iy))
    cvz, caz = cv[2], ca[2]
    if z > 0.0:  # on the ground: no sinking, and no descent left to command
        z, vz, cvz, caz = 0.0, min(vz, 0.0), min(cvz, 0.0), min(caz, 0.0)
    return State(x, y, z, vx, vy, vz, ax, ay, cv[0], cv[1], cvz, ca[0], ca[1], caz, ix, iy)


def speed_xy(s: State) -> float:
    return math.hypot(s.vx, s.vy)


def clip_xy(vx: float, vy: float, vmax: float) -> tuple[float, float]:
    """Scale a horizontal vector down to at most ``vmax``, keeping its direction."""
    n = math.hypot(vx, vy)
    if n <= vmax or n == 0.0:
        return vx, vy
    return vx * vmax / n, vy * vmax / n
