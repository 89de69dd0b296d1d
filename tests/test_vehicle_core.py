"""The sans-IO vehicle core, wired in memory (no sockets): behaviour and determinism."""

import math

import pytest
from conftest import quick_vehicle as Vehicle  # the quick boot: ArduCopter's is tested apart

from sim_vehicles import response
from sim_vehicles.wire.codec import FrameCodec
from sim_vehicles.wire.dialect import command_long
from sim_vehicles.wire.dialect import mavlink as m

GCS = FrameCodec(255, 190)
S = 1_000_000


def from_gcs(msg):
    """The message as the vehicle gets it from the GCS that armed it: through real frames."""
    (out,) = GCS.decode(GCS.encode(msg))
    return out


def cmd(v, now, command, *p, tgt=1):
    msg = command_long(tgt, command, *p)
    # round-trip through real frames so the source ids are what a GCS would send
    (msg,) = GCS.decode(GCS.encode(msg))
    v.receive(msg, now)
    out = v.tick(now)
    acks = [o for o in out if o.get_type() == "COMMAND_ACK" and o.command == command]
    return acks[-1] if acks else None, out


def fly_ready(v, now=3 * S):
    v.tick(now)
    cmd(v, now, m.MAV_CMD_DO_SET_MODE, 1, 4)
    assert cmd(v, now, m.MAV_CMD_COMPONENT_ARM_DISARM, 1)[0].result == m.MAV_RESULT_ACCEPTED
    assert cmd(v, now, m.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, 0, 0, 0, 5)[0].result == m.MAV_RESULT_ACCEPTED
    return now


def test_heartbeat_at_1hz_and_identity():
    v = Vehicle(3)
    out = v.tick(10 * S)
    hbs = [o for o in out if o.get_type() == "HEARTBEAT"]
    assert len(hbs) == 11  # t = 0, 1, ..., 10 s
    hb = hbs[0]
    assert hb.type == m.MAV_TYPE_QUADROTOR and hb.autopilot == m.MAV_AUTOPILOT_ARDUPILOTMEGA
    assert hb.custom_mode == 0  # STABILIZE at boot, as ArduCopter
    assert v.params["SYSID_THISMAV"] == 3


def test_ack_addressed_to_sender():
    v = Vehicle(1)
    ack, _ = cmd(v, S, m.MAV_CMD_DO_SET_MODE, 1, 4)
    assert (ack.result, ack.target_system, ack.target_component) == (m.MAV_RESULT_ACCEPTED, 255, 190)


def test_prearm_refusal_then_arm():
    v = Vehicle(1)
    cmd(v, 0, m.MAV_CMD_DO_SET_MODE, 1, 4)
    ack, out = cmd(v, S // 2, m.MAV_CMD_COMPONENT_ARM_DISARM, 1)
    assert ack.result == m.MAV_RESULT_FAILED
    assert any(o.get_type() == "STATUSTEXT" and b"Need Position Estimate" in o.text.encode() for o in out if hasattr(o, "text"))
    ack, _ = cmd(v, 3 * S, m.MAV_CMD_COMPONENT_ARM_DISARM, 1)
    assert ack.result == m.MAV_RESULT_ACCEPTED and v.autopilot.armed


def test_takeoff_climbs_and_holds_altitude():
    v = Vehicle(1)
    now = fly_ready(v)
    v.tick(now + 10 * S)
    assert -v.state.z == pytest.approx(5.0, abs=0.05)
    assert v.autopilot.landed_state() == m.MAV_LANDED_STATE_IN_AIR


def test_takeoff_refused_when_not_armed_or_bad_altitude():
    v = Vehicle(1)
    v.tick(3 * S)
    cmd(v, 3 * S, m.MAV_CMD_DO_SET_MODE, 1, 4)
    assert cmd(v, 3 * S, m.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, 0, 0, 0, 5)[0].result == m.MAV_RESULT_FAILED
    cmd(v, 3 * S, m.MAV_CMD_COMPONENT_ARM_DISARM, 1)
    for bad in (math.nan, -3.0, 1e9, math.inf):
        assert cmd(v, 3 * S, m.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, 0, 0, 0, bad)[0].result == m.MAV_RESULT_DENIED
    assert v.state.z == 0.0 and v.autopilot.takeoff_alt is None


def test_velocity_setpoint_moves_then_times_out():
    v = Vehicle(1)
    now = fly_ready(v)
    now += 10 * S
    v.tick(now)
    sp = m.MAVLink_set_position_target_local_ned_message(0, 1, 1, m.MAV_FRAME_LOCAL_NED, 0x0DC7, 0, 0, 0, 4.0, 0, 0, 0, 0, 0, 0, 0)
    v.receive(from_gcs(sp), now)
    v.tick(now + S)
    assert 0.0 < v.state.vx < 4.0 * 0.9  # WPNAV_ACCEL, PSC_JERK_XY and the lag: not there yet
    v.tick(now + 29 * S // 10)
    assert v.state.vx == pytest.approx(4.0, abs=0.05)
    r = response.for_flavour(v.params, False)
    # an S-curve to 4 m/s, then 4 m/s: the distance is 4 m/s over the time less what the rise and the lag lost
    assert v.state.x == pytest.approx(4.0 * (2.9 - response.lost_time_s(r.accel_xy, r.jerk_xy, r.lag_s, 4.0)), abs=0.05)
    v.tick(now + 10 * S)  # GUID_TIMEOUT = 3 s: the vehicle stops and holds
    assert abs(v.state.vx) < 0.05
    assert -v.state.z == pytest.approx(5.0, abs=0.05)


def test_position_setpoint_reached():
    v = Vehicle(1)
    now = fly_ready(v) + 10 * S
    v.tick(now)
    sp = m.MAVLink_set_position_target_local_ned_message(0, 1, 1, m.MAV_FRAME_LOCAL_NED, 0x0DF8, 30.0, -20.0, -10.0, 0, 0, 0, 0, 0, 0, 0, 0)
    v.receive(from_gcs(sp), now)
    v.tick(now + 60 * S)
    assert (v.state.x, v.state.y, v.state.z) == pytest.approx((30.0, -20.0, -10.0), abs=0.05)


@pytest.mark.parametrize(
    "vals",
    [(math.nan, 0, 0), (0, math.inf, 0), (100.0, 0, 0), (0, 0, 50.0)],
)
def test_bad_velocity_setpoints_denied_and_never_reach_kinematics(vals):
    v = Vehicle(1)
    now = fly_ready(v) + 10 * S
    v.tick(now)
    before = v.state
    msg = m.MAVLink_set_position_target_local_ned_message(0, 1, 1, m.MAV_FRAME_LOCAL_NED, 0x0DC7, 0, 0, 0, *vals, 0, 0, 0, 0, 0)
    v.receive(from_gcs(msg), now)
    acks = [o for o in v.tick(now) if o.get_type() == "COMMAND_ACK"]
    assert acks and acks[0].command == m.MAVLINK_MSG_ID_SET_POSITION_TARGET_LOCAL_NED
    assert acks[0].result == m.MAV_RESULT_DENIED
    assert v.autopilot.setpoint is None
    v.tick(now + S)
    assert math.isfinite(v.state.x) and abs(v.state.x - before.x) < 0.1


def test_land_disarms_on_touchdown_and_rtl_returns_home():
    v = Vehicle(1)
    now = fly_ready(v) + 8 * S
    v.tick(now)
    sp = m.MAVLink_set_position_target_local_ned_message(0, 1, 1, 1, 0x0DF8, 40.0, 0, -5.0, 0, 0, 0, 0, 0, 0, 0, 0)
    v.receive(from_gcs(sp), now)
    now += 30 * S
    v.tick(now)
    assert cmd(v, now, m.MAV_CMD_NAV_RETURN_TO_LAUNCH)[0].result == m.MAV_RESULT_ACCEPTED
    now += 120 * S
    out = v.tick(now)
    assert math.hypot(v.state.x, v.state.y) < 1.0 and v.state.z == 0.0
    assert not v.autopilot.armed
    assert any(o.get_type() == "STATUSTEXT" and "Disarming" in o.text for o in out)


def test_auto_disarm_when_takeoff_does_not_follow():
    v = Vehicle(1)
    v.tick(3 * S)
    cmd(v, 3 * S, m.MAV_CMD_DO_SET_MODE, 1, 4)
    cmd(v, 3 * S, m.MAV_CMD_COMPONENT_ARM_DISARM, 1)
    v.tick(12 * S)
    assert v.autopilot.armed
    v.tick(14 * S)  # DISARM_DELAY = 10 s
    assert not v.autopilot.armed


def test_unsupported_command_gets_unsupported():
    v = Vehicle(1)
    ack, _ = cmd(v, S, m.MAV_CMD_DO_SET_SERVO, 1, 1500)
    assert ack.result == m.MAV_RESULT_UNSUPPORTED


def test_foreign_target_dropped_and_counted():
    v = Vehicle(1)
    ack, _ = cmd(v, S, m.MAV_CMD_DO_SET_MODE, 1, 4, tgt=7)
    assert ack is None and v.ignored["foreign_target"] == 1
    assert v.autopilot.mode.name == "STABILIZE"


def test_streams_by_interval_and_data_stream():
    v = Vehicle(1)
    v.tick(3 * S)
    cmd(v, 3 * S, m.MAV_CMD_SET_MESSAGE_INTERVAL, m.MAVLINK_MSG_ID_LOCAL_POSITION_NED, 100_000)
    out = v.tick(13 * S)
    assert sum(o.get_type() == "LOCAL_POSITION_NED" for o in out) == 100
    v.receive(m.MAVLink_request_data_stream_message(1, 1, m.MAV_DATA_STREAM_EXTRA3, 4, 1), 13 * S)
    out = v.tick(23 * S)
    assert sum(o.get_type() == "BATTERY_STATUS" for o in out) == 40
    assert sum(o.get_type() == "SYSTEM_TIME" for o in out) == 40
    cmd(v, 23 * S, m.MAV_CMD_SET_MESSAGE_INTERVAL, m.MAVLINK_MSG_ID_LOCAL_POSITION_NED, -1)
    assert not any(o.get_type() == "LOCAL_POSITION_NED" for o in v.tick(25 * S))
    for bad in ((math.nan, 1000), (m.MAVLINK_MSG_ID_LOCAL_POSITION_NED, -5), (9999, 1000)):
        assert cmd(v, 25 * S, m.MAV_CMD_SET_MESSAGE_INTERVAL, *bad)[0].result == m.MAV_RESULT_DENIED


def test_request_message_one_shot():
    v = Vehicle(1)
    v.tick(3 * S)
    ack, out = cmd(v, 3 * S, m.MAV_CMD_REQUEST_MESSAGE, m.MAVLINK_MSG_ID_AUTOPILOT_VERSION)
    assert ack.result == m.MAV_RESULT_ACCEPTED
    (av,) = [o for o in out if o.get_type() == "AUTOPILOT_VERSION"]
    assert av.capabilities & m.MAV_PROTOCOL_CAPABILITY_MAVLINK2
    ack, out = cmd(v, 3 * S, m.MAV_CMD_REQUEST_MESSAGE, m.MAVLINK_MSG_ID_HOME_POSITION)
    assert ack.result == m.MAV_RESULT_ACCEPTED and any(o.get_type() == "HOME_POSITION" for o in out)


def test_home_unavailable_before_position_estimate():
    v = Vehicle(1)
    ack, _ = cmd(v, S // 2, m.MAV_CMD_GET_HOME_POSITION)
    assert ack.result == m.MAV_RESULT_FAILED  # as ArduCopter before EKF origin


def test_battery_telemetry_reports_energy():
    v = Vehicle(1)
    now = fly_ready(v)
    cmd(v, now, m.MAV_CMD_SET_MESSAGE_INTERVAL, m.MAVLINK_MSG_ID_BATTERY_STATUS, 1_000_000)
    out = v.tick(now + 60 * S)
    bats = [o for o in out if o.get_type() == "BATTERY_STATUS"]
    assert bats[-1].energy_consumed > bats[0].energy_consumed > 0
    # about 60 s of ~349 W (ArduCopter SITL's quad): 20.9 kJ = 209 hJ, plus the climb
    assert 200 <= bats[-1].energy_consumed - bats[0].energy_consumed <= 225
    assert bats[-1].battery_remaining < 100


def test_same_seed_same_bytes_other_seed_differs():
    def run(seed):
        v = Vehicle(1, seed=seed)
        codec = FrameCodec(1, 1)
        cmd(v, 0, m.MAV_CMD_SET_MESSAGE_INTERVAL, m.MAVLINK_MSG_ID_GPS_RAW_INT, 200_000)
        now = fly_ready(v)
        blob = b"".join(codec.encode(o) for o in v.tick(now + 5 * S))
        return blob

    assert run(1) == run(1)
    assert run(1) != run(2)


def test_params_list_read_set():
    v = Vehicle(2)
    v.tick(S)  # past the values ArduPilot saves, and so sends, as it boots
    v.receive(m.MAVLink_param_request_list_message(2, 1), S)
    vals = [o for o in v.tick(S) if o.get_type() == "PARAM_VALUE"]
    assert len(vals) == len(v.params) and [p.param_index for p in vals] == list(range(len(vals)))
    assert all(p.param_count == len(vals) for p in vals)
    v.receive(m.MAVLink_param_set_message(2, 1, b"RTL_ALT", 2500.0, m.MAV_PARAM_TYPE_REAL32), S)
    (echo,) = [o for o in v.tick(S) if o.get_type() == "PARAM_VALUE"]
    assert echo.param_id == "RTL_ALT" and echo.param_value == 2500.0 and v.params["RTL_ALT"] == 2500.0
    for bad in (math.nan, 1e9):
        v.receive(m.MAVLink_param_set_message(2, 1, b"RTL_ALT", bad, m.MAV_PARAM_TYPE_REAL32), 0)
        (echo,) = [o for o in v.tick(0) if o.get_type() == "PARAM_VALUE"]
        assert echo.param_value == 2500.0
    v.receive(m.MAVLink_param_request_read_message(2, 1, b"SYSID_THISMAV", -1), 0)
    (val,) = [o for o in v.tick(0) if o.get_type() == "PARAM_VALUE"]
    assert val.param_value == 2.0


def _sys_status(v, now):
    v.streams.set(m.MAVLINK_MSG_ID_SYS_STATUS, 100_000, v.now_us)
    msgs = [o for o in v.tick(now) if o.get_type() == "SYS_STATUS"]
    msg = msgs[-1]
    return msg.onboard_control_sensors_present, msg.onboard_control_sensors_enabled, msg.onboard_control_sensors_health


def test_sys_status_bits_are_arducopters():
    """The (present, enabled, health) triples ArduCopter SITL sent in the fixture log, state by state."""
    from pathlib import Path

    from sim_vehicles.wire.tlog_read import read

    log = read(Path(__file__).parent / "fixtures" / "arducopter-sitl-guided-square.tlog")
    mav = m.MAVLink(None)
    real = {(x.onboard_control_sensors_present, x.onboard_control_sensors_enabled, x.onboard_control_sensors_health)
            for f in log.frames if f.msgid == m.MAVLINK_MSG_ID_SYS_STATUS for x in [mav.decode(bytearray(f.raw))]}
    v = Vehicle(1)
    booting = _sys_status(v, S // 2)  # STABILIZE, no position estimate, no GPS yet
    assert booting == (0x5371FC0F, 0x52419C0F, 0x47519C0F) and booting in real
    v.tick(3 * S)
    cmd(v, 3 * S, m.MAV_CMD_DO_SET_MODE, 1, 4)
    ready = _sys_status(v, 3 * S + 200_000)  # GUIDED, estimate and pre-arm checks good, disarmed
    assert ready == (0x5371FC2F, 0x5261FC2F, 0x5771FC2F) and ready in real
    assert cmd(v, 4 * S, m.MAV_CMD_COMPONENT_ARM_DISARM, 1)[0].result == m.MAV_RESULT_ACCEPTED
    flying = _sys_status(v, 4 * S + 200_000)  # armed: logging on
    assert flying == (0x5371FC2F, 0x5361FC2F, 0x5771FC2F) and flying in real
    # the geofence is present and healthy but never enabled: ground stations see no breach
    for present, enabled, health in (booting, ready, flying):
        assert present & health & m.MAV_SYS_STATUS_GEOFENCE and not enabled & m.MAV_SYS_STATUS_GEOFENCE
