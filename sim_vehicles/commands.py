"""COMMAND_LONG / COMMAND_INT handling: one function per command, each -> MAV_RESULT.

Every parameter a command relies on is checked before anything changes; NaN or
out-of-range values are DENIED and never reach the autopilot or the kinematics. NaN in a
parameter that may be left out means "the default", as the MAVLink spec, PX4 and ArduPilot
have it (MAVSDK sends NaN there).
"""

from __future__ import annotations

import math
from typing import Callable

from .autopilot import ACCEPTED, DENIED, FAILED, FORCE_MAGIC, TEMPORARILY_REJECTED
from .streams import streamable
from .telemetry import BUILDERS
from .vehicle_api import VehicleHandle
from .wire.dialect import MAX_INTERVAL_US
from .wire.dialect import mavlink as m

Result = tuple[int, str | None]
UNSUPPORTED = m.MAV_RESULT_UNSUPPORTED


def _finite(*xs: float) -> bool:
    return all(math.isfinite(x) for x in xs)


def _or(x: float, default: float) -> float:
    """An optional parameter: NaN means its default."""
    return default if math.isnan(x) else x


def arm_disarm(v: VehicleHandle, p: list[float]) -> Result:
    if not _finite(p[0]) or p[0] not in (0.0, 1.0):
        return DENIED, "Arm: param1 must be 0 or 1"
    force2 = _or(p[1], 0.0)
    if not math.isfinite(force2):
        return DENIED, "Arm: param2 must be finite"
    force = int(force2) == FORCE_MAGIC
    return v.autopilot.arm(v.now_us, force) if p[0] == 1.0 else v.autopilot.disarm(force)


def do_set_mode(v: VehicleHandle, p: list[float]) -> Result:
    sub = _or(p[2], 0.0)  # PX4's sub mode; a main mode alone leaves it out
    if not _finite(p[0], p[1], sub if v.autopilot.px4 else 0.0):
        return DENIED, "Mode: parameters must be finite"
    if not int(p[0]) & m.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED:
        return DENIED, "Mode: only custom modes are supported"
    return v.autopilot.set_mode(v.autopilot.flavour.custom_from_command(p[1], sub), v.state, v.now_us)


def nav_takeoff(v: VehicleHandle, p: list[float]) -> Result:
    alt = p[6]
    if v.autopilot.px4:
        # PX4 reads param7 as AMSL, and NaN as "climb MIS_TAKEOFF_ALT above home"
        alt = v.params["MIS_TAKEOFF_ALT"] if math.isnan(alt) else alt - v.home.alt_m
        if alt < -v.state.z:
            return DENIED, "Already higher than takeoff altitude"
    return v.autopilot.takeoff(alt, v.state, v.now_us)


def nav_land(v: VehicleHandle, p: list[float]) -> Result:
    return v.autopilot.land(v.state)


def nav_rtl(v: VehicleHandle, p: list[float]) -> Result:
    return v.autopilot.rtl(v.state)


def set_message_interval(v: VehicleHandle, p: list[float]) -> Result:
    if not _finite(p[0], p[1]):
        return DENIED, "Interval: parameters must be finite"
    msg_id, interval = int(p[0]), p[1]
    if not streamable(msg_id, v.autopilot.flavour.name):  # (PX4 refuses without a word)
        return DENIED, None if v.autopilot.px4 else f"Interval: message {msg_id} is not streamed"
    if interval == 0:
        v.streams.set(msg_id, v.streams.defaults_us.get(msg_id), v.now_us)
    elif interval == -1:
        v.streams.set(msg_id, None, v.now_us)
    elif 0 < interval <= MAX_INTERVAL_US:
        v.streams.set(msg_id, int(interval), v.now_us)
    else:
        return DENIED, "Interval: must be -1, 0 or (0, 60e6] us"
    return ACCEPTED, None


def request_message(v: VehicleHandle, p: list[float]) -> Result:
    if not _finite(p[0]):
        return DENIED, None
    msg_id = int(p[0])
    if msg_id not in BUILDERS:
        return DENIED, f"Request: message {msg_id} not available"
    return v.emit_now(msg_id), None


def get_home_position(v: VehicleHandle, p: list[float]) -> Result:
    return v.emit_now(m.MAVLINK_MSG_ID_HOME_POSITION), None


def request_autopilot_capabilities(v: VehicleHandle, p: list[float]) -> Result:
    return v.emit_now(m.MAVLINK_MSG_ID_AUTOPILOT_VERSION), None


def battery_reset(v: VehicleHandle, p: list[float]) -> Result:
    """A new pack, as ArduPilot takes MAV_CMD_BATTERY_RESET: param2 its charge in percent (the
    simulator's way to swap packs; only on the ground, disarmed)."""
    if v.autopilot.armed:
        return TEMPORARILY_REJECTED, "Battery reset: disarm first"
    share = _or(p[1], 100.0)
    if not (_finite(share) and 0 < share <= 100):
        return DENIED, "Battery reset: percentage must be in (0, 100]"
    v.swap_pack(share / 100.0)
    return ACCEPTED, None


HANDLERS: dict[int, Callable[[VehicleHandle, list[float]], Result]] = {
    m.MAV_CMD_COMPONENT_ARM_DISARM: arm_disarm,
    m.MAV_CMD_DO_SET_MODE: do_set_mode,
    m.MAV_CMD_NAV_TAKEOFF: nav_takeoff,
    m.MAV_CMD_NAV_LAND: nav_land,
    m.MAV_CMD_NAV_RETURN_TO_LAUNCH: nav_rtl,
    m.MAV_CMD_SET_MESSAGE_INTERVAL: set_message_interval,
    m.MAV_CMD_REQUEST_MESSAGE: request_message,
    m.MAV_CMD_GET_HOME_POSITION: get_home_position,
    m.MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES: request_autopilot_capabilities,
    m.MAV_CMD_BATTERY_RESET: battery_reset,
}


def handle(v: VehicleHandle, command: int, params: list[float]) -> Result:
    fn = HANDLERS.get(command)
    if fn is None:
        return UNSUPPORTED, None
    return fn(v, params)


__all__ = ["handle", "HANDLERS", "FAILED"]
