"""The MAVLink 2 dialect both sides use, its ids, the set-point type masks and the mode numbers.

The ardupilotmega dialect is a superset of common, so ArduPilot ground-station extras parse
as what they are instead of as foreign frames; the vehicles themselves send only common
messages. Nothing here uses pymavlink.mavutil's global state.
"""

from pymavlink.dialects.v20 import ardupilotmega as mavlink

#: Command the fleet's simulator component takes to advance lockstep time (param1 = dt in ms).
CMD_LOCKSTEP_ADVANCE = mavlink.MAV_CMD_USER_1
#: System and component id of the fleet's simulator component (lockstep clock).
SIM_SYSID = 250
SIM_COMPID = mavlink.MAV_COMP_ID_USER1

_M = mavlink
#: The longest interval SET_MESSAGE_INTERVAL takes, in µs (a minute; -1 stops a stream, 0 restores its default).
MAX_INTERVAL_US = 60e6
#: The events protocol's messages (common.xml's EVENT, CURRENT_EVENT_SEQUENCE, REQUEST_EVENT,
#: RESPONSE_EVENT_ERROR): pymavlink's bundled dialect lacks them, PX4 sends them.
MSG_ID_EVENT, MSG_ID_CURRENT_EVENT_SEQUENCE, MSG_ID_REQUEST_EVENT, MSG_ID_RESPONSE_EVENT_ERROR = 410, 411, 412, 413
#: SET_POSITION_TARGET type masks: which fields a set-point leaves out.
IGNORE_POSITION = _M.POSITION_TARGET_TYPEMASK_X_IGNORE | _M.POSITION_TARGET_TYPEMASK_Y_IGNORE | _M.POSITION_TARGET_TYPEMASK_Z_IGNORE
IGNORE_VELOCITY = _M.POSITION_TARGET_TYPEMASK_VX_IGNORE | _M.POSITION_TARGET_TYPEMASK_VY_IGNORE | _M.POSITION_TARGET_TYPEMASK_VZ_IGNORE
IGNORE_ACCEL = _M.POSITION_TARGET_TYPEMASK_AX_IGNORE | _M.POSITION_TARGET_TYPEMASK_AY_IGNORE | _M.POSITION_TARGET_TYPEMASK_AZ_IGNORE
_IGNORE_YAW = _M.POSITION_TARGET_TYPEMASK_YAW_IGNORE | _M.POSITION_TARGET_TYPEMASK_YAW_RATE_IGNORE
#: velocity only (0x0DC7): position, acceleration and yaw ignored
TYPEMASK_VELOCITY = IGNORE_POSITION | IGNORE_ACCEL | _IGNORE_YAW
#: position only (0x0DF8): velocity, acceleration and yaw ignored
TYPEMASK_POSITION = IGNORE_VELOCITY | IGNORE_ACCEL | _IGNORE_YAW


class CopterMode:
    """ArduCopter's custom-mode numbers (HEARTBEAT custom_mode, DO_SET_MODE param2)."""

    STABILIZE, ALT_HOLD, GUIDED, LOITER, RTL, LAND, POSHOLD, BRAKE = 0, 2, 4, 5, 6, 9, 16, 17


def px4_mode(main: int, sub: int = 0) -> int:
    """PX4 packs its main and sub mode into custom_mode's bytes 2 and 3."""
    return (main << 16) | (sub << 24)


class Px4Mode:
    """PX4's custom-mode numbers, as px4_mode(main, sub)."""

    MANUAL, ALTCTL, POSCTL = px4_mode(1), px4_mode(2), px4_mode(3)
    AUTO_READY, AUTO_TAKEOFF, AUTO_LOITER = px4_mode(4, 1), px4_mode(4, 2), px4_mode(4, 3)
    AUTO_RTL, AUTO_LAND = px4_mode(4, 5), px4_mode(4, 6)
    OFFBOARD, STABILIZED = px4_mode(6), px4_mode(7)


__all__ = ["mavlink", "command_long", "CMD_LOCKSTEP_ADVANCE", "SIM_SYSID", "SIM_COMPID", "TYPEMASK_VELOCITY", "TYPEMASK_POSITION",
           "IGNORE_POSITION", "IGNORE_VELOCITY", "IGNORE_ACCEL", "CopterMode", "Px4Mode", "px4_mode"]


def command_long(target_system: int, command: int, *params: float, target_component: int = 1) -> mavlink.MAVLink_command_long_message:
    """A COMMAND_LONG with up to 7 parameters; the ones not given are 0 (confirmation 0)."""
    if len(params) > 7:
        raise ValueError(f"COMMAND_LONG takes at most 7 parameters, got {len(params)}")
    p = [float(x) for x in params] + [0.0] * (7 - len(params))
    return mavlink.MAVLink_command_long_message(target_system, target_component, command, 0, *p)
