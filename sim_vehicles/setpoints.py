"""SET_POSITION_TARGET_* -> a validated set-point in local NED, or the reason it is refused."""

from __future__ import annotations

import math

from .autopilot import Setpoint
from .geo import geodetic_to_ned
from .vehicle_api import VehicleHandle
from .wire.dialect import IGNORE_POSITION as IGNORE_POS
from .wire.dialect import IGNORE_VELOCITY as IGNORE_VEL
from .wire.dialect import mavlink as m

LOCAL_FRAMES = (m.MAV_FRAME_LOCAL_NED, m.MAV_FRAME_LOCAL_OFFSET_NED, m.MAV_FRAME_BODY_NED, m.MAV_FRAME_BODY_OFFSET_NED)
GLOBAL_FRAMES = (
    m.MAV_FRAME_GLOBAL_INT,
    m.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
    m.MAV_FRAME_GLOBAL_TERRAIN_ALT_INT,
    m.MAV_FRAME_GLOBAL,
    m.MAV_FRAME_GLOBAL_RELATIVE_ALT,
)


def _rotate(yaw: float, fwd: float, right: float) -> tuple[float, float]:
    c, s = math.cos(yaw), math.sin(yaw)
    return fwd * c - right * s, fwd * s + right * c


def _check(v: VehicleHandle, vel, pos) -> str | None:
    vals = [x for t in (vel, pos) if t is not None for x in t]
    if not all(math.isfinite(x) for x in vals):
        return "set-point has NaN or infinite values"
    if vel is not None:
        if math.hypot(vel[0], vel[1]) > v.params["SIM_SPEED_MAX"] or abs(vel[2]) > 10.0:
            return "velocity set-point beyond the vehicle's envelope"
    if pos is not None:
        if math.hypot(pos[0], pos[1]) > v.params["SIM_FENCE_RAD"] or not -500.0 <= pos[2] <= 0.0:
            return "position set-point outside the fence"
    return None


def from_local(v: VehicleHandle, msg) -> tuple[Setpoint | None, str | None]:
    if msg.coordinate_frame not in LOCAL_FRAMES:
        return None, f"frame {msg.coordinate_frame} not supported"
    s, tm = v.state, msg.type_mask
    vel = None if tm & IGNORE_VEL == IGNORE_VEL else (msg.vx, msg.vy, msg.vz)
    pos = None if tm & IGNORE_POS == IGNORE_POS else (msg.x, msg.y, msg.z)
    body = msg.coordinate_frame in (m.MAV_FRAME_BODY_NED, m.MAV_FRAME_BODY_OFFSET_NED)
    if vel is not None and body:
        vel = (*_rotate(v.yaw, vel[0], vel[1]), vel[2])
    if pos is not None and msg.coordinate_frame != m.MAV_FRAME_LOCAL_NED:
        dx, dy = _rotate(v.yaw, pos[0], pos[1]) if body else pos[:2]
        pos = (s.x + dx, s.y + dy, s.z + pos[2])
    if vel is None and pos is None:
        return None, "type_mask ignores both position and velocity"
    why = _check(v, vel, pos)
    return (None, why) if why else (Setpoint(vel if pos is None else None, pos, v.now_us), None)


def from_global(v: VehicleHandle, msg) -> tuple[Setpoint | None, str | None]:
    if msg.coordinate_frame not in GLOBAL_FRAMES:
        return None, f"frame {msg.coordinate_frame} not supported"
    tm = msg.type_mask
    vel = None if tm & IGNORE_VEL == IGNORE_VEL else (msg.vx, msg.vy, msg.vz)
    pos = None
    if tm & IGNORE_POS != IGNORE_POS:
        lat, lon = msg.lat_int / 1e7, msg.lon_int / 1e7
        absolute = msg.coordinate_frame in (m.MAV_FRAME_GLOBAL_INT, m.MAV_FRAME_GLOBAL)
        alt = msg.alt if absolute else v.home.alt_m + msg.alt
        pos = geodetic_to_ned(v.home, lat, lon, alt) if math.isfinite(alt) else (math.nan,) * 3
    if vel is None and pos is None:
        return None, "type_mask ignores both position and velocity"
    why = _check(v, vel, pos)
    return (None, why) if why else (Setpoint(vel if pos is None else None, pos, v.now_us), None)
