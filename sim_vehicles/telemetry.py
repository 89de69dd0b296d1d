"""Telemetry messages built from a vehicle's state: what its state reads like on the wire.

Until the EKF has an origin (SIM_EKF_ORIGIN_S) the vehicle behaves like ArduCopter before it:
GLOBAL_POSITION_INT carries lat/lon 0 and LOCAL_POSITION_NED and HOME_POSITION are withheld.
"""

from __future__ import annotations

import math

from . import battery as bat
from . import fence
from . import kinematics as kin
from .geo import ned_to_geodetic
from .telemetry_px4 import BUILDERS as PX4_BUILDERS
from .vehicle_api import VehicleState
from .wire.dialect import mavlink as m

_S = m.MAV_SYS_STATUS_SENSOR_3D_GYRO | m.MAV_SYS_STATUS_SENSOR_3D_ACCEL
# What ArduCopter 4.x SITL (quad, default params, no fence configured) sets, as its log in
# tests/fixtures shows: present 0x5371fc2f once GPS is found; the geofence present, never
# enabled, and healthy; logging enabled while armed; position and altitude control enabled in
# the modes that have them; the proximity health bit set though no sensor is present.
_PRESENT = (
    _S | m.MAV_SYS_STATUS_SENSOR_3D_MAG | m.MAV_SYS_STATUS_SENSOR_ABSOLUTE_PRESSURE
    | m.MAV_SYS_STATUS_SENSOR_ANGULAR_RATE_CONTROL | m.MAV_SYS_STATUS_SENSOR_ATTITUDE_STABILIZATION
    | m.MAV_SYS_STATUS_SENSOR_YAW_POSITION | m.MAV_SYS_STATUS_SENSOR_Z_ALTITUDE_CONTROL
    | m.MAV_SYS_STATUS_SENSOR_XY_POSITION_CONTROL | m.MAV_SYS_STATUS_SENSOR_MOTOR_OUTPUTS
    | m.MAV_SYS_STATUS_SENSOR_RC_RECEIVER | m.MAV_SYS_STATUS_GEOFENCE | m.MAV_SYS_STATUS_AHRS
    | m.MAV_SYS_STATUS_TERRAIN | m.MAV_SYS_STATUS_LOGGING | m.MAV_SYS_STATUS_SENSOR_BATTERY
    | m.MAV_SYS_STATUS_PREARM_CHECK | m.MAV_SYS_STATUS_SENSOR_PROPULSION
)
_GPS = m.MAV_SYS_STATUS_SENSOR_GPS
_PREARM = m.MAV_SYS_STATUS_PREARM_CHECK
_XY, _Z = m.MAV_SYS_STATUS_SENSOR_XY_POSITION_CONTROL, m.MAV_SYS_STATUS_SENSOR_Z_ALTITUDE_CONTROL
NO_XY_CONTROL = {"STABILIZE", "ALT_HOLD", "MANUAL", "STABILIZED", "ALTCTL"}
NO_Z_CONTROL = {"STABILIZE", "MANUAL", "STABILIZED"}


def sensor_bits(v: VehicleState) -> tuple[int, int, int]:
    """SYS_STATUS (present, enabled, health), as ArduCopter sets them in this state."""
    ap, now = v.autopilot, v.now_us
    gps = _GPS if ap.position_ready(now) else 0
    present = _PRESENT | gps
    control = (0 if ap.mode.name in NO_XY_CONTROL else _XY) | (0 if ap.mode.name in NO_Z_CONTROL else _Z)
    enabled = present & ~(m.MAV_SYS_STATUS_GEOFENCE | _XY | _Z) | control
    if not ap.armed:
        enabled &= ~m.MAV_SYS_STATUS_LOGGING
    if not ap.position_ready(now):
        enabled &= ~m.MAV_SYS_STATUS_AHRS
    health = present & ~(_XY | _Z) | control | m.MAV_SYS_STATUS_SENSOR_PROXIMITY
    if not ap.position_ready(now):  # the pre-arm bit is healthy before arming is allowed, as on
        health &= ~_PREARM  # ArduCopter, which then still refuses "Need Position Estimate"
    if ap.px4 and not ap.ready(now):
        health &= ~_PREARM  # PX4 sets it when its checks pass (MAVSDK's health_all_ok follows)
    if not ap.position_ready(now):
        health &= ~m.MAV_SYS_STATUS_AHRS
    if not math.isinf(min(fence.limits(v.params, ap.px4))):  # a fence in force: enabled, unhealthy while breached
        enabled |= m.MAV_SYS_STATUS_GEOFENCE
        if ap.fence_breach is not None:
            health &= ~m.MAV_SYS_STATUS_GEOFENCE
    return present, enabled, health


U16_MAX = 65535


PX4_MANUAL_INPUT = {"MANUAL", "ALTCTL", "POSCTL", "STABILIZED"}


def _base_mode(v: VehicleState) -> int:
    """ArduCopter: manual input always, guided in GUIDED (81 / 89). PX4: stabilised but in
    MANUAL, manual input in the stick modes, auto and guided in AUTO.* (29 disarmed in
    AUTO.LOITER, 145 armed in OFFBOARD, as PX4 SITL sends)."""
    ap = v.autopilot
    base = m.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED | (m.MAV_MODE_FLAG_SAFETY_ARMED if ap.armed else 0)
    if not ap.px4:
        base |= m.MAV_MODE_FLAG_STABILIZE_ENABLED | m.MAV_MODE_FLAG_MANUAL_INPUT_ENABLED
        return base | (m.MAV_MODE_FLAG_GUIDED_ENABLED if ap.mode.behaviour == "guided" else 0)
    name = ap.mode.name
    base |= 0 if name == "MANUAL" else m.MAV_MODE_FLAG_STABILIZE_ENABLED
    base |= m.MAV_MODE_FLAG_MANUAL_INPUT_ENABLED if name in PX4_MANUAL_INPUT else 0
    return base | (m.MAV_MODE_FLAG_AUTO_ENABLED | m.MAV_MODE_FLAG_GUIDED_ENABLED if name.startswith("AUTO.") else 0)


def heartbeat(v: VehicleState) -> m.MAVLink_message:
    ap = v.autopilot
    base = _base_mode(v)
    status = m.MAV_STATE_ACTIVE if ap.armed else m.MAV_STATE_STANDBY
    if ap.px4 and not ap.armed and not ap.ready(v.now_us):
        status = m.MAV_STATE_UNINIT  # PX4 reports UNINIT until its pre-flight checks pass
    return m.MAVLink_heartbeat_message(
        m.MAV_TYPE_QUADROTOR, ap.flavour.autopilot, base, ap.mode.custom_mode, status, 3
    )


def sys_status(v: VehicleState) -> m.MAVLink_message:
    present, enabled, health = sensor_bits(v)
    volts = bat.voltage_v(v.battery_params, v.battery)
    return m.MAVLink_sys_status_message(
        present, enabled, health, 0, int(volts * 1000), int(v.power_w / volts * 100),
        int(100 * bat.remaining_fraction(v.battery_params, v.battery)), 0, 0, 0, 0, 0, 0,
    )


def battery_status(v: VehicleState) -> m.MAVLink_message:
    p, b = v.battery_params, v.battery
    volts = bat.voltage_v(p, b)
    cells = [U16_MAX] * 10
    cells[0] = int(volts * 1000)
    metered = not v.autopilot.px4 or v.params["SIM_BATT_CURRENT"] >= 1
    return m.MAVLink_battery_status_message(
        0, m.MAV_BATTERY_FUNCTION_ALL, m.MAV_BATTERY_TYPE_LIPO, 32767, cells,
        int(v.power_w / volts * 100) if metered else -1, int(b.charge_mah) if metered else -1,
        int(b.energy_j / 100.0) if metered else -1, int(100 * bat.remaining_fraction(p, b)),
        0, m.MAV_BATTERY_CHARGE_STATE_OK,  # ArduPilot sends the extensions: a 41-byte payload, not 36
    )


def _geodetic(v: VehicleState) -> tuple[int, int, int]:
    s = v.state
    lat, lon, alt = ned_to_geodetic(v.home, s.x, s.y, s.z)
    return int(round(lat * 1e7)), int(round(lon * 1e7)), int(round(alt * 1000))


def global_position_int(v: VehicleState) -> m.MAVLink_message | None:
    if v.autopilot.px4 and not v.autopilot.position_ready(v.now_us):
        return None  # PX4 sends none before its estimate; ArduCopter sends lat/lon 0
    s, (nx, ny, nz) = v.state, v.velocity_noise()
    lat, lon, alt = _geodetic(v) if v.autopilot.position_ready(v.now_us) else (0, 0, 0)
    hdg = int(round(math.degrees(v.yaw + v.heading_noise()) % 360 * 100)) % 36000
    return m.MAVLink_global_position_int_message(
        v.now_us // 1000, lat, lon, alt, int(round(-s.z * 1000)),
        int(round((s.vx + nx) * 100)), int(round((s.vy + ny) * 100)), int(round((s.vz + nz) * 100)), hdg,
    )


def local_position_ned(v: VehicleState) -> m.MAVLink_message | None:
    if not v.autopilot.local_ready(v.now_us):
        return None
    s, (nx, ny, nz) = v.state, v.velocity_noise()
    return m.MAVLink_local_position_ned_message(v.now_us // 1000, s.x, s.y, s.z, s.vx + nx, s.vy + ny, s.vz + nz)


def attitude(v: VehicleState) -> m.MAVLink_message | None:
    if v.autopilot.px4 and not v.autopilot.position_ready(v.now_us):
        return None
    roll, pitch = kin.tilt(v.state, v.yaw, bat.G)
    return m.MAVLink_attitude_message(v.now_us // 1000, roll, pitch, v.yaw, 0.0, 0.0, 0.0)


def gps_raw_int(v: VehicleState) -> m.MAVLink_message:
    s = v.state
    if not v.autopilot.position_ready(v.now_us):
        return m.MAVLink_gps_raw_int_message(v.now_us, 1, 0, 0, 0, U16_MAX, U16_MAX, 0, 0, 0)
    sigma = v.params["SIM_GPS_NOISE"]
    n, e = v.gps_noise(sigma)
    lat, lon, alt = ned_to_geodetic(v.home, s.x + n, s.y + e, s.z)
    cog = int(round(math.degrees(math.atan2(s.vy, s.vx)) % 360 * 100)) % 36000
    return m.MAVLink_gps_raw_int_message(
        v.now_us, m.GPS_FIX_TYPE_3D_FIX, int(round(lat * 1e7)), int(round(lon * 1e7)),
        int(round(alt * 1000)), 70, 120, int(round(kin.speed_xy(s) * 100)), cog, 12,
    )


def home_position(v: VehicleState) -> m.MAVLink_message | None:
    if not v.autopilot.position_ready(v.now_us):
        return None
    h = v.home
    return m.MAVLink_home_position_message(
        int(round(h.lat_deg * 1e7)), int(round(h.lon_deg * 1e7)), int(round(h.alt_m * 1000)),
        0.0, 0.0, 0.0, [1.0, 0.0, 0.0, 0.0], 0.0, 0.0, 0.0, v.now_us,
    )


def gps_global_origin(v: VehicleState) -> m.MAVLink_message | None:
    if not v.autopilot.position_ready(v.now_us):
        return None
    h = v.home
    return m.MAVLink_gps_global_origin_message(int(round(h.lat_deg * 1e7)), int(round(h.lon_deg * 1e7)), int(round(h.alt_m * 1000)),
                                               v.now_us)


def timesync(v: VehicleState) -> m.MAVLink_message:
    """A time-synchronisation request (tc1 = 0): both autopilots start one themselves."""
    return m.MAVLink_timesync_message(0, v.now_us * 1000)


def extended_sys_state(v: VehicleState) -> m.MAVLink_message:
    return m.MAVLink_extended_sys_state_message(m.MAV_VTOL_STATE_UNDEFINED, v.autopilot.landed_state())


def system_time(v: VehicleState) -> m.MAVLink_message:
    unix = v.epoch_unix_us + v.now_us if v.epoch_unix_us else 0
    return m.MAVLink_system_time_message(unix, v.now_us // 1000)


def vfr_hud(v: VehicleState) -> m.MAVLink_message:
    s = v.state
    spd = kin.speed_xy(s)
    hdg = int(math.degrees(v.yaw) % 360)
    throttle = int(min(100, 100 * v.power_w / (2 * v.battery_params.hover_w)))
    return m.MAVLink_vfr_hud_message(spd, spd, hdg, throttle, v.home.alt_m - s.z, -s.vz)


def autopilot_version(v: VehicleState) -> m.MAVLink_message:
    caps = (
        m.MAV_PROTOCOL_CAPABILITY_MAVLINK2
        | m.MAV_PROTOCOL_CAPABILITY_COMMAND_INT
        | m.MAV_PROTOCOL_CAPABILITY_SET_POSITION_TARGET_LOCAL_NED
        | m.MAV_PROTOCOL_CAPABILITY_SET_POSITION_TARGET_GLOBAL_INT
        | m.MAV_PROTOCOL_CAPABILITY_PARAM_FLOAT
        | m.MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_C_CAST
        | m.MAV_PROTOCOL_CAPABILITY_MISSION_INT
    )
    sw = (4 << 24) | (5 << 16) | (0 << 8) | m.FIRMWARE_VERSION_TYPE_OFFICIAL
    return m.MAVLink_autopilot_version_message(
        caps, sw, 0, 0, 0, [0] * 8, [0] * 8, [0] * 8, 0, 0, 0x4D54_0000 + v.sysid
    )


EKF_ATTITUDE_S = 0.5
"""VehicleState seconds after boot until the EKF has an attitude (before: uninitialised)."""
_EKF_NO_POSITION = (m.EKF_ATTITUDE | m.EKF_VELOCITY_HORIZ | m.EKF_VELOCITY_VERT | m.EKF_POS_VERT_ABS
                    | m.EKF_CONST_POS_MODE)  # 0x0a7: attitude, no GPS yet, holding a constant position
_EKF_POSITION = (m.EKF_ATTITUDE | m.EKF_VELOCITY_HORIZ | m.EKF_VELOCITY_VERT | m.EKF_POS_HORIZ_REL | m.EKF_POS_HORIZ_ABS
                 | m.EKF_POS_VERT_ABS | m.EKF_PRED_POS_HORIZ_REL | m.EKF_PRED_POS_HORIZ_ABS)  # 0x33f: GPS in use


def ekf_status_report(v: VehicleState) -> m.MAVLink_message:
    """The flags ArduCopter's EKF reports (the fixture log: 0x400, then 0x0a7, then 0x33f),
    following the simulator's own estimate: uninitialised, attitude only, then the absolute
    position it needs to arm (SIM_PREARM_S)."""
    if v.now_us < EKF_ATTITUDE_S * 1e6:
        return m.MAVLink_ekf_status_report_message(m.EKF_UNINITIALIZED, 0.0, 0.0, 0.0, 0.0, 0.0)
    if not v.autopilot.ready(v.now_us):
        return m.MAVLink_ekf_status_report_message(_EKF_NO_POSITION, 0.0, 0.0, 0.0, 0.0, 0.0)
    return m.MAVLink_ekf_status_report_message(_EKF_POSITION, 0.02, 0.01, 0.01, 0.02, 0.0)


BUILDERS = {
    m.MAVLINK_MSG_ID_HEARTBEAT: heartbeat,
    m.MAVLINK_MSG_ID_SYS_STATUS: sys_status,
    m.MAVLINK_MSG_ID_BATTERY_STATUS: battery_status,
    m.MAVLINK_MSG_ID_GLOBAL_POSITION_INT: global_position_int,
    m.MAVLINK_MSG_ID_LOCAL_POSITION_NED: local_position_ned,
    m.MAVLINK_MSG_ID_ATTITUDE: attitude,
    m.MAVLINK_MSG_ID_GPS_RAW_INT: gps_raw_int,
    m.MAVLINK_MSG_ID_HOME_POSITION: home_position,
    m.MAVLINK_MSG_ID_EXTENDED_SYS_STATE: extended_sys_state,
    m.MAVLINK_MSG_ID_SYSTEM_TIME: system_time,
    m.MAVLINK_MSG_ID_VFR_HUD: vfr_hud,
    m.MAVLINK_MSG_ID_AUTOPILOT_VERSION: autopilot_version,
    m.MAVLINK_MSG_ID_EKF_STATUS_REPORT: ekf_status_report,
    m.MAVLINK_MSG_ID_GPS_GLOBAL_ORIGIN: gps_global_origin,
    m.MAVLINK_MSG_ID_TIMESYNC: timesync,
    **PX4_BUILDERS,
}
