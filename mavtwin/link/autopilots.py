"""How each autopilot family is flown: its guided mode, bring-up order, takeoff and set-points.

Pure data and functions. A session picks one from the vehicle's first heartbeat (its
``autopilot`` field), so one fleet may mix ArduPilot and PX4 vehicles and no flag is needed.

- ArduPilot (ArduCopter): GUIDED first (custom mode 4), then arm, then NAV_TAKEOFF with param7
  the altitude above home; a velocity set-point holds for GUID_TIMEOUT (3 s), so one per slot
  is enough.
- PX4: arm, NAV_TAKEOFF with param7 in AMSL (home's altitude plus the climb), then OFFBOARD,
  encoded as main mode 6 in DO_SET_MODE param2. PX4 enters OFFBOARD only while set-points
  stream, and leaves it as a failsafe once none came for COM_OF_LOSS_T (1 s by default), so
  the session streams its set-point at a quarter of that, and asks for the value first.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from pymavlink import mavutil

from sim_vehicles.wire.dialect import CopterMode, Px4Mode
from sim_vehicles.wire.dialect import mavlink as m


@dataclass(frozen=True)
class Control:
    family: str
    guided_name: str
    guided_mode: int
    """HEARTBEAT custom_mode of the guided mode: the switch is confirmed by heartbeat."""
    set_mode_params: tuple[float, ...]
    """DO_SET_MODE parameters that ask for the guided mode."""
    mode_before_arm: bool
    """ArduPilot takes off inside GUIDED; PX4 takes off in AUTO.TAKEOFF, then goes OFFBOARD."""
    takeoff_amsl: bool
    """NAV_TAKEOFF param7 is AMSL (PX4), not above home (ArduPilot)."""
    stream_setpoints: bool
    """Set-points must keep coming, not once per slot (PX4's offboard-loss failsafe)."""
    quiet_unasked: bool
    """Streams arrive unasked and cost bytes: switch off the ones the twin does not read. PX4's
    offboard port streams about 30 types at up to 100 Hz; ArduPilot streams only what some
    ground station asked for, and that station may be watching beside the twin."""
    loss_param: str | None = None
    """The parameter that says how soon set-points are missed."""
    capacity_param: str | None = None
    """The battery capacity parameter (mAh): what the pack holds, for the reserve and the swaps
    (``twin.pack_swaps``), and where energy must be estimated from the remaining percentage
    (PX4 SITL reports no current and no energy)."""
    bytewise: bool = False
    """An integer parameter's value travels as its bytes in the float (PX4), not cast (ArduPilot);
    and PX4 ignores a PARAM_SET in another type than the parameter's (``wire.param_encoding``)."""


ARDUPILOT = Control("ArduPilot", "GUIDED", CopterMode.GUIDED, (m.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, CopterMode.GUIDED),
                    mode_before_arm=True, takeoff_amsl=False, stream_setpoints=False, quiet_unasked=False,
                    capacity_param="BATT_CAPACITY")
PX4 = Control("PX4", "OFFBOARD", Px4Mode.OFFBOARD, (m.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, Px4Mode.OFFBOARD >> 16, 0),
              mode_before_arm=False, takeoff_amsl=True, stream_setpoints=True, quiet_unasked=True, loss_param="COM_OF_LOSS_T",
              capacity_param="BAT1_CAPACITY", bytewise=True)

PX4_LOSS_DEFAULT_S = 1.0
"""COM_OF_LOSS_T's default, used until the vehicle says otherwise."""


def mode_name(control: Control, custom_mode: int | None) -> str:
    """A HEARTBEAT custom mode by the autopilot's own name (its number where it has none)."""
    if custom_mode is None:
        return "an unknown mode"
    if control is PX4:
        name = mavutil.interpret_px4_mode(m.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, custom_mode)
    else:
        name = mavutil.mode_mapping_acm.get(custom_mode)  # (number -> name, despite its name)
    return name if name and name != "UNKNOWN" else f"custom mode {custom_mode}"


def fence_params(control: Control, radius_m: float, ceiling_m: float) -> tuple[tuple[str, float, int], ...]:
    """The parameters, with their types, that set the autopilot's own fence to a circle of
    ``radius_m`` about home and a ceiling ``ceiling_m`` above it, returning home on a breach;
    in the order set (the switch last, so the fence is never on with another's limits)."""
    real, i32, i8 = m.MAV_PARAM_TYPE_REAL32, m.MAV_PARAM_TYPE_INT32, m.MAV_PARAM_TYPE_INT8
    if control is PX4:  # GF_ACTION 3: Return
        return (("GF_MAX_HOR_DIST", radius_m, real), ("GF_MAX_VER_DIST", ceiling_m, real), ("GF_ACTION", 3.0, i32))
    # FENCE_TYPE 3: the ceiling and the circle; FENCE_ACTION 1: RTL (or land)
    return (("FENCE_RADIUS", radius_m, real), ("FENCE_ALT_MAX", ceiling_m, real), ("FENCE_TYPE", 3.0, i8), ("FENCE_ACTION", 1.0, i8),
            ("FENCE_ENABLE", 1.0, i8))


def for_autopilot(autopilot: int | None) -> Control:
    """The way to fly a vehicle whose heartbeat names this autopilot (anything else: ArduPilot's)."""
    return PX4 if autopilot == m.MAV_AUTOPILOT_PX4 else ARDUPILOT


def takeoff_params(control: Control, alt_m: float, home_amsl_m: float) -> tuple[float, ...]:
    """NAV_TAKEOFF's seven parameters. PX4 reads finite param5/6 as a takeoff position (0, 0 is
    off the coast of Africa) and NaN as "here", as the MAVLink spec has it; ArduCopter reads
    only param7 (above home), and is sent 0 in the others."""
    if control.takeoff_amsl:
        nan = math.nan
        return (nan, 0.0, 0.0, nan, nan, nan, home_amsl_m + alt_m)
    return (0.0, 0.0, 0.0, 0.0, 0.0, 0.0, alt_m)


def setpoint_period_s(loss_s: float, ceiling_s: float) -> float:
    """Resend a set-point this often: four times inside the loss timeout, never slower than asked."""
    if not math.isfinite(loss_s) or loss_s <= 0:
        loss_s = PX4_LOSS_DEFAULT_S
    return max(0.02, min(ceiling_s, loss_s / 4))


DATA_STREAM_GROUP = {
    # REQUEST_DATA_STREAM's group for a stream, for autopilots without SET_MESSAGE_INTERVAL
    m.MAVLINK_MSG_ID_LOCAL_POSITION_NED: m.MAV_DATA_STREAM_POSITION,
    m.MAVLINK_MSG_ID_GLOBAL_POSITION_INT: m.MAV_DATA_STREAM_POSITION,
    m.MAVLINK_MSG_ID_BATTERY_STATUS: m.MAV_DATA_STREAM_EXTRA3,
    m.MAVLINK_MSG_ID_SYSTEM_TIME: m.MAV_DATA_STREAM_EXTRA3,
}
