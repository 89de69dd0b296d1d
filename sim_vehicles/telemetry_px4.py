"""The messages only the px4 flavour streams, and the rates PX4 streams on its offboard port.

PX4 SITL's offboard API port (14540) runs MAVLink in its "onboard" mode and streams about 30
message types unasked, the fast ones at tens of Hz (HIGHRES_IMU 47 Hz, LOCAL_POSITION_NED
28 Hz were measured). The vehicle's one port plays that port here. Estimate-derived messages
are absent until the estimator is valid, as on PX4: the local ones (LOCAL_POSITION_NED,
ODOMETRY, ALTITUDE, POSITION_TARGET_LOCAL_NED) from SIM_LOCAL_POS_S (SIH: 1.9 s), the global ones
and the attitude from SIM_EKF_ORIGIN_S (34 s).
"""

from __future__ import annotations

import math

from . import battery as bat
from . import kinematics as kin
from .geo import ned_to_geodetic
from .vehicle_api import VehicleState
from .wire.dialect import mavlink as m

NAN = math.nan


def _estimate(v: VehicleState) -> bool:
    return v.autopilot.position_ready(v.now_us)


def _quaternion(roll: float, pitch: float, yaw: float) -> list[float]:
    cr, sr, cp, sp, cy, sy = (f(a / 2) for a in (roll, pitch, yaw) for f in (math.cos, math.sin))
    return [cr * cp * cy + sr * sp * sy, sr * cp * cy - cr * sp * sy, cr * sp * cy + sr * cp * sy, cr * cp * sy - sr * sp * cy]


def highres_imu(v: VehicleState) -> m.MAVLink_message:
    s = v.state
    alt = v.home.alt_m - s.z
    pressure = 1013.25 * (1 - 2.25577e-5 * alt) ** 5.25588
    return m.MAVLink_highres_imu_message(v.now_us, s.ax, s.ay, -bat.G, 0.0, 0.0, 0.0, 0.21, 0.01, 0.42,
                                         pressure, 0.0, alt, 25.0, 0x1FFF, 0)


def attitude_quaternion(v: VehicleState) -> m.MAVLink_message | None:
    if not _estimate(v):
        return None
    roll, pitch = kin.tilt(v.state, v.yaw, bat.G)
    return m.MAVLink_attitude_quaternion_message(v.now_us // 1000, *_quaternion(roll, pitch, v.yaw), 0.0, 0.0, 0.0, [0.0] * 4)


def altitude(v: VehicleState) -> m.MAVLink_message | None:
    if not v.autopilot.local_ready(v.now_us):
        return None
    amsl = v.home.alt_m - v.state.z
    return m.MAVLink_altitude_message(v.now_us, amsl, amsl, -v.state.z, -v.state.z, NAN, NAN)


def odometry(v: VehicleState) -> m.MAVLink_message | None:
    if not v.autopilot.local_ready(v.now_us):
        return None
    s = v.state
    roll, pitch = kin.tilt(v.state, v.yaw, bat.G)
    return m.MAVLink_odometry_message(v.now_us, m.MAV_FRAME_LOCAL_NED, m.MAV_FRAME_BODY_FRD, s.x, s.y, s.z,
                                      _quaternion(roll, pitch, v.yaw), s.vx, s.vy, s.vz, 0.0, 0.0, 0.0,
                                      [NAN] * 21, [NAN] * 21, 0, m.MAV_ESTIMATOR_TYPE_GPS_INS, 100)


def position_target_local_ned(v: VehicleState) -> m.MAVLink_message | None:
    if not v.autopilot.local_ready(v.now_us):
        return None
    sp = v.autopilot.setpoint
    x, y, z = sp.position if sp is not None and sp.position else (v.state.x, v.state.y, v.state.z)
    vx, vy, vz = sp.velocity if sp is not None and sp.velocity else (0.0, 0.0, 0.0)
    return m.MAVLink_position_target_local_ned_message(v.now_us // 1000, m.MAV_FRAME_LOCAL_NED, 0, x, y, z, vx, vy, vz,
                                                       0.0, 0.0, 0.0, v.yaw, 0.0)


def position_target_global_int(v: VehicleState) -> m.MAVLink_message | None:
    if not _estimate(v):
        return None
    s = v.state
    lat, lon, alt = ned_to_geodetic(v.home, s.x, s.y, s.z)
    return m.MAVLink_position_target_global_int_message(v.now_us // 1000, m.MAV_FRAME_GLOBAL_INT, 0, int(round(lat * 1e7)),
                                                        int(round(lon * 1e7)), alt, s.vx, s.vy, s.vz, 0.0, 0.0, 0.0, v.yaw, 0.0)


def attitude_target(v: VehicleState) -> m.MAVLink_message:
    roll, pitch = kin.tilt(v.state, v.yaw, bat.G)
    # disarmed, PX4 SITL reports an idle thrust of 0.001 (so its frame is never cut short)
    thrust = min(1.0, 0.5 * v.power_w / max(v.battery_params.hover_w, 1.0)) if v.autopilot.armed else 0.001
    return m.MAVLink_attitude_target_message(v.now_us // 1000, 0, _quaternion(roll, pitch, v.yaw), 0.0, 0.0, 0.0, thrust)


def estimator_status(v: VehicleState) -> m.MAVLink_message:
    flags = (m.ESTIMATOR_ATTITUDE | m.ESTIMATOR_VELOCITY_HORIZ | m.ESTIMATOR_VELOCITY_VERT | m.ESTIMATOR_POS_HORIZ_REL
             | m.ESTIMATOR_POS_HORIZ_ABS | m.ESTIMATOR_POS_VERT_ABS) if _estimate(v) else 0
    return m.MAVLink_estimator_status_message(v.now_us, flags, 0.02, 0.01, 0.01, 0.02, 0.0, 0.0, 0.5, 0.8)


def vibration(v: VehicleState) -> m.MAVLink_message:
    return m.MAVLink_vibration_message(v.now_us, 0.01, 0.01, 0.01, 0, 0, 0)


def servo_output_raw(v: VehicleState) -> m.MAVLink_message:
    pwm = 1000 + int(min(1000, 500 * v.power_w / max(v.battery_params.hover_w, 1.0))) if v.autopilot.armed else 900
    # the outputs PX4 does not drive report its disarmed value, 900: all 16, as SITL sends them
    return m.MAVLink_servo_output_raw_message(v.now_us % 2**32, 0, *([pwm] * 4), *([900] * 12))


def distance_sensor(v: VehicleState) -> m.MAVLink_message:
    """SIH's downward range finder (0.1 to 100 m, in cm)."""
    return m.MAVLink_distance_sensor_message(v.now_us // 1000, 10, 10000, max(10, int(round(-v.state.z * 100))),
                                             m.MAV_DISTANCE_SENSOR_LASER, 0, m.MAV_SENSOR_ROTATION_PITCH_270, 0)


BUILDERS = {
    m.MAVLINK_MSG_ID_HIGHRES_IMU: highres_imu,
    m.MAVLINK_MSG_ID_ATTITUDE_QUATERNION: attitude_quaternion,
    m.MAVLINK_MSG_ID_ALTITUDE: altitude,
    m.MAVLINK_MSG_ID_ODOMETRY: odometry,
    m.MAVLINK_MSG_ID_POSITION_TARGET_LOCAL_NED: position_target_local_ned,
    m.MAVLINK_MSG_ID_POSITION_TARGET_GLOBAL_INT: position_target_global_int,
    m.MAVLINK_MSG_ID_ATTITUDE_TARGET: attitude_target,
    m.MAVLINK_MSG_ID_ESTIMATOR_STATUS: estimator_status,
    m.MAVLINK_MSG_ID_VIBRATION: vibration,
    m.MAVLINK_MSG_ID_SERVO_OUTPUT_RAW: servo_output_raw,
    m.MAVLINK_MSG_ID_DISTANCE_SENSOR: distance_sensor,
}

#: What PX4 (v1.15) streams unasked on its onboard port, in Hz of vehicle time.
ONBOARD_HZ = {
    m.MAVLINK_MSG_ID_TIMESYNC: 10,
    m.MAVLINK_MSG_ID_HIGHRES_IMU: 50,
    m.MAVLINK_MSG_ID_LOCAL_POSITION_NED: 30,
    m.MAVLINK_MSG_ID_ATTITUDE: 100,
    m.MAVLINK_MSG_ID_ALTITUDE: 10,
    m.MAVLINK_MSG_ID_ODOMETRY: 30,
    m.MAVLINK_MSG_ID_ATTITUDE_QUATERNION: 50,
    m.MAVLINK_MSG_ID_ATTITUDE_TARGET: 10,
    m.MAVLINK_MSG_ID_BATTERY_STATUS: 0.5,
    m.MAVLINK_MSG_ID_ESTIMATOR_STATUS: 1,
    m.MAVLINK_MSG_ID_EXTENDED_SYS_STATE: 5,
    m.MAVLINK_MSG_ID_GLOBAL_POSITION_INT: 50,
    m.MAVLINK_MSG_ID_GPS_RAW_INT: 5,
    m.MAVLINK_MSG_ID_HOME_POSITION: 0.5,
    m.MAVLINK_MSG_ID_POSITION_TARGET_GLOBAL_INT: 10,
    m.MAVLINK_MSG_ID_POSITION_TARGET_LOCAL_NED: 10,
    m.MAVLINK_MSG_ID_SERVO_OUTPUT_RAW: 10,
    m.MAVLINK_MSG_ID_SYS_STATUS: 5,
    m.MAVLINK_MSG_ID_SYSTEM_TIME: 1,
    m.MAVLINK_MSG_ID_VFR_HUD: 10,
    m.MAVLINK_MSG_ID_VIBRATION: 0.5,
    m.MAVLINK_MSG_ID_DISTANCE_SENSOR: 10,
}
