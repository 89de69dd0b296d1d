"""The px4 flavour answers as PX4 SITL (v1.15, SIH quad) did for a ground station, sans-IO."""

import math

import pytest
from conftest import quick_vehicle
from test_vehicle_core import S, cmd, from_gcs

from sim_vehicles import response
from sim_vehicles.fleet_config import FleetConfig
from sim_vehicles.modes import PX4
from sim_vehicles.vehicle import Vehicle
from sim_vehicles.wire.dialect import TYPEMASK_VELOCITY, Px4Mode
from sim_vehicles.wire.dialect import mavlink as m
from sim_vehicles.wire.errors import BadValue

NAN = math.nan
OFFBOARD_MAIN = 6


def px4(**params):
    return quick_vehicle(1, flavour=PX4, params=params)


def last(out, kind):
    return [o for o in out if o.get_type() == kind][-1]


def setpoint(v, now, vn=0.0, ve=0.0, vd=0.0):
    v.receive(from_gcs(m.MAVLink_set_position_target_local_ned_message(
        0, 1, 1, m.MAV_FRAME_LOCAL_NED, TYPEMASK_VELOCITY, 0, 0, 0, vn, ve, vd, 0, 0, 0, 0, 0)), now)
    return v.tick(now)


def arm_nan(v, now):
    """MAVSDK's arm(): param1 = 1 and every other parameter NaN."""
    return cmd(v, now, m.MAV_CMD_COMPONENT_ARM_DISARM, 1, *[NAN] * 6)[0]


def airborne(v, now=3 * S, alt=5.0):
    """Armed and up at ``alt`` (MIS_TAKEOFF_ALT set, NAV_TAKEOFF with NaN, as MAVSDK flies it)."""
    v.tick(now)
    v.receive(from_gcs(m.MAVLink_param_set_message(1, 1, b"MIS_TAKEOFF_ALT", alt, m.MAV_PARAM_TYPE_REAL32)), now)
    v.tick(now)
    assert arm_nan(v, now).result == m.MAV_RESULT_ACCEPTED
    assert cmd(v, now, m.MAV_CMD_NAV_TAKEOFF, *[NAN] * 7)[0].result == m.MAV_RESULT_ACCEPTED
    return now


def test_nan_means_default_in_both_flavours():
    for flavour in ("px4", "ardupilot"):
        v = px4() if flavour == "px4" else quick_vehicle(1)
        v.tick(3 * S)
        if flavour == "ardupilot":
            cmd(v, 3 * S, m.MAV_CMD_DO_SET_MODE, 1, 4)
        assert arm_nan(v, 3 * S).result == m.MAV_RESULT_ACCEPTED, flavour
        assert v.autopilot.armed
    v = px4()
    v.tick(3 * S)
    assert cmd(v, 3 * S, m.MAV_CMD_COMPONENT_ARM_DISARM, NAN)[0].result == m.MAV_RESULT_DENIED  # param1 is not optional
    ack, _ = cmd(v, 3 * S, m.MAV_CMD_DO_SET_MODE, 1, 3, NAN)  # POSCTL: a main mode, its sub mode left out
    assert ack.result == m.MAV_RESULT_ACCEPTED and v.autopilot.mode.name == "POSCTL"


def test_takeoff_climbs_to_mis_takeoff_alt_and_param7_is_amsl():
    v = px4()
    v.receive(from_gcs(m.MAVLink_param_request_read_message(1, 1, b"MIS_TAKEOFF_ALT", -1)), 0)
    assert last(v.tick(0), "PARAM_VALUE").param_value == pytest.approx(2.5)
    now = airborne(v, alt=5.0)
    assert v.autopilot.mode.name == "AUTO.TAKEOFF"
    v.tick(now + 20 * S)
    assert v.autopilot.mode.name == "AUTO.LOITER" and -v.state.z == pytest.approx(5.0, abs=0.1)
    w = px4()
    w.tick(3 * S)
    arm_nan(w, 3 * S)
    ack, out = cmd(w, 3 * S, m.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, 0, 0, 0, 5.0)  # 5 m AMSL, home at 584 m
    assert ack.result == m.MAV_RESULT_DENIED and any(b"Already higher" in o.text.encode() for o in out if o.get_type() == "STATUSTEXT")
    home = w.home.alt_m
    assert cmd(w, 3 * S, m.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, 0, 0, 0, home + 4.0)[0].result == m.MAV_RESULT_ACCEPTED
    assert w.autopilot.takeoff_alt == pytest.approx(4.0)


def test_takeoff_ramps_up_as_px4_does():
    v = px4()
    now = airborne(v, alt=5.0)
    v.tick(now + 2 * S)
    early = -v.state.z
    v.tick(now + 9 * S)
    # the ramp (3 s to 1.5 m/s): well under 1.5 m/s at first, at 5 m within 9 s (PX4 SITL: 4.5 m at ~9 s)
    assert 0.3 < early < 2.0 and -v.state.z == pytest.approx(5.0, abs=0.3)


def test_heartbeat_flags_and_system_status_progress_as_px4s():
    v = Vehicle(1, flavour=PX4)  # PX4's own boot timing
    hb = last(v.tick(10 * S), "HEARTBEAT")
    assert (hb.base_mode, hb.custom_mode, hb.system_status) == (29, Px4Mode.AUTO_LOITER, m.MAV_STATE_UNINIT)
    out = v.tick(33 * S)
    # SIH's local estimate exists 1.9 s after boot; the global one and the attitude come with GPS
    assert not [o for o in out if o.get_type() in ("ATTITUDE", "GLOBAL_POSITION_INT")]
    local = [o for o in out if o.get_type() in ("LOCAL_POSITION_NED", "ODOMETRY")]
    assert local and min(o.time_boot_ms if hasattr(o, "time_boot_ms") else o.time_usec // 1000 for o in local) >= 1900
    assert last(out, "HEARTBEAT").system_status == m.MAV_STATE_UNINIT
    out = v.tick(35 * S)
    assert {"ATTITUDE", "GLOBAL_POSITION_INT", "LOCAL_POSITION_NED"} <= {o.get_type() for o in out}
    # checks not passed yet: refused for now, in PX4's words (SITL: "Arming denied: Resolve system health failures first")
    refused, said = cmd(v, 35 * S, m.MAV_CMD_COMPONENT_ARM_DISARM, 1, *[NAN] * 6)
    assert refused.result == m.MAV_RESULT_TEMPORARILY_REJECTED
    chunks = [o for o in said if o.get_type() == "STATUSTEXT"]  # 52 bytes: two chunks of one id, as SITL sent them
    assert [o.text for o in chunks] == ["Arming denied: Resolve system health failures firs", "t\t"]
    assert chunks[0].id == chunks[1].id > 0 and [o.chunk_seq for o in chunks] == [0, 1]
    hb = last(v.tick(37 * S), "HEARTBEAT")
    assert hb.system_status == m.MAV_STATE_STANDBY
    v.receive(from_gcs(m.MAVLink_param_set_message(1, 1, b"MIS_TAKEOFF_ALT", 5.0, m.MAV_PARAM_TYPE_REAL32)), 37 * S)
    refused, said = cmd(v, 37 * S, m.MAV_CMD_COMPONENT_ARM_DISARM, 1, *[NAN] * 6)  # its velocity still settling
    assert refused.result == m.MAV_RESULT_TEMPORARILY_REJECTED
    assert "Preflight Fail: horizontal velocity unstable" in [o.text for o in said if o.get_type() == "STATUSTEXT"]
    _, said = cmd(v, 37 * S + S // 4, m.MAV_CMD_COMPONENT_ARM_DISARM, 1, *[NAN] * 6)
    assert "Armed by external command\t" in [o.text for o in said if o.get_type() == "STATUSTEXT"]
    cmd(v, 37 * S + S // 4, m.MAV_CMD_NAV_TAKEOFF, *[NAN] * 7)
    hb = last(v.tick(38 * S), "HEARTBEAT")
    assert (hb.base_mode, hb.custom_mode, hb.system_status) == (157, Px4Mode.AUTO_TAKEOFF, m.MAV_STATE_ACTIVE)
    setpoint(v, 38 * S)
    assert cmd(v, 38 * S, m.MAV_CMD_DO_SET_MODE, 1, OFFBOARD_MAIN, NAN)[0].result == m.MAV_RESULT_ACCEPTED
    for k in (1, 2, 3):  # at 4 Hz: within PX4 SITL's COM_OF_LOSS_T of 0.5 s
        setpoint(v, 38 * S + k * 250_000)
    hb = last(v.tick(39 * S), "HEARTBEAT")  # (the heartbeat's phase: 0.76 s, from its start at 2.76 s)
    assert (hb.base_mode, hb.custom_mode) == (145, 393216)


def test_setpoints_are_kept_silently_and_offboard_needs_the_stream():
    v = px4()
    now = airborne(v)
    v.tick(now + 10 * S)
    now += 10 * S
    ack, _ = cmd(v, now, m.MAV_CMD_DO_SET_MODE, 1, OFFBOARD_MAIN)
    assert ack.result == m.MAV_RESULT_TEMPORARILY_REJECTED and v.autopilot.mode.name == "AUTO.LOITER"
    out = setpoint(v, now, vn=2.0)
    assert not [o for o in out if o.get_type() == "COMMAND_ACK"]  # kept, not answered
    assert v.autopilot.mode.name == "AUTO.LOITER" and v.state.vx == 0.0
    assert cmd(v, now, m.MAV_CMD_DO_SET_MODE, 1, OFFBOARD_MAIN)[0].result == m.MAV_RESULT_ACCEPTED
    for k in range(1, 21):  # 5 s at 4 Hz: the stream holds OFFBOARD (COM_OF_LOSS_T: 0.5 s)
        setpoint(v, now + k * 250_000, vn=2.0)
    # flown as PX4's velocity loop flies 2 m/s from a hover (fitted to SITL: SIH's drag, the PI loop), 5 s of it
    (flown, *_), *_ = response.advance((0.0, 0.0, 0.0), (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), (2.0, 0.0, 0.0),
                                       response.for_flavour(v.params, True), 5.0)
    assert v.autopilot.mode.name == "OFFBOARD" and v.state.x == pytest.approx(flown, abs=0.05) and 5.0 < flown < 9.0


@pytest.mark.parametrize("action,mode", [(0, "AUTO.LOITER"), (4, "AUTO.LAND"), (3, "AUTO.RTL")])
def test_offboard_loss_is_a_failsafe(action, mode):
    v = px4(COM_OBL_RC_ACT=action)
    now = airborne(v)
    now += 10 * S
    v.tick(now)
    setpoint(v, now, vn=1.0)
    cmd(v, now, m.MAV_CMD_DO_SET_MODE, 1, OFFBOARD_MAIN)
    loss_us = round(v.params["COM_OF_LOSS_T"] * 1e6)  # PX4 SITL's 0.5 s
    out = v.tick(now + loss_us * 9 // 10)
    assert v.autopilot.mode.name == "OFFBOARD"
    out = v.tick(now + loss_us * 11 // 10)  # COM_OF_LOSS_T after the last set-point
    assert v.autopilot.mode.name == mode
    assert any("offboard control lost" in o.text for o in out if o.get_type() == "STATUSTEXT")


def test_armed_without_takeoff_disarms_after_com_disarm_prflt():
    v = px4()
    v.tick(3 * S)
    arm_nan(v, 3 * S)
    v.tick(12 * S)
    assert v.autopilot.armed
    v.tick(13 * S + 100_000)
    assert not v.autopilot.armed


def test_landing_is_detected_then_disarms_then_loiter():
    v = px4()
    now = airborne(v)
    now += 12 * S
    v.tick(now)
    assert cmd(v, now, m.MAV_CMD_NAV_LAND)[0].result == m.MAV_RESULT_ACCEPTED
    t = now
    touched = landed = disarmed = None
    while t < now + 40 * S and disarmed is None:
        t += 100_000
        v.tick(t)
        if touched is None and -v.state.z < 0.03:
            touched = t
        if landed is None and v.autopilot.landed:
            landed = t
        if not v.autopilot.armed:
            disarmed = t
    # 5 m at MPC_LAND_SPEED 0.7 m/s, the land detector, then COM_DISARM_LAND 2 s (SITL: 17.2 s, 19.2 s)
    assert 6.5 * S < touched - now < 8.5 * S
    assert 15 * S < landed - now < 19 * S and (disarmed - landed) == pytest.approx(2 * S, abs=200_000)
    assert v.autopilot.mode.name == "AUTO.LOITER"


def test_onboard_streams_are_px4s():
    v = px4()
    out = v.tick(13 * S)  # 12 s past the (quick) estimate
    kinds = {o.get_type() for o in out}
    assert len(kinds) >= 20, sorted(kinds)
    rate = {k: sum(o.get_type() == k for o in out if o.get_type() == k) for k in ("HIGHRES_IMU", "LOCAL_POSITION_NED")}
    on = 13 - v.params["SIM_MAVLINK_S"]
    assert 45 * on <= rate["HIGHRES_IMU"] <= 51 * on  # streamed from the start of PX4's MAVLink instance
    assert 28 * 12 <= rate["LOCAL_POSITION_NED"] <= 31 * 12  # from the estimate on
    assert "EKF_STATUS_REPORT" not in kinds
    ack, _ = cmd(v, 13 * S, m.MAV_CMD_SET_MESSAGE_INTERVAL, m.MAVLINK_MSG_ID_HIGHRES_IMU, -1)
    assert ack.result == m.MAV_RESULT_ACCEPTED
    assert "HIGHRES_IMU" not in {o.get_type() for o in v.tick(14 * S)}


def test_px4_parameters_belong_to_the_px4_flavour():
    assert FleetConfig(count=1, flavour="px4", params=(("COM_OF_LOSS_T", 2.0),)).params
    with pytest.raises(BadValue, match="COM_OF_LOSS_T: not a parameter of the ardupilot flavour"):
        FleetConfig(count=1, params=(("COM_OF_LOSS_T", 2.0),))


def test_px4_says_takeoff_detected_once_it_lifts_off():
    v = px4()
    now = airborne(v)
    out = v.tick(now + 20 * S)  # spool-up, the climb, the hold
    texts = [o.text for o in out if o.get_type() == "STATUSTEXT"]
    assert texts == ["Takeoff detected\t"] and -v.state.z > 4.0  # as PX4 SITL's land detector says, once


def test_px4_denies_the_first_arms_while_its_velocity_settles_and_says_why_once():
    v = px4(SIM_ARM_UNSTABLE_S=1.2)  # the px4 flavour's default: PX4 SITL armed 1.6 s after its first try
    v.tick(2 * S)  # the pre-arm checks pass at SIM_PREARM_S = 2 s
    ack, out = cmd(v, 2 * S, m.MAV_CMD_COMPONENT_ARM_DISARM, 1)
    texts = [o.text for o in out if o.get_type() == "STATUSTEXT"]
    assert ack.result == m.MAV_RESULT_TEMPORARILY_REJECTED and not v.autopilot.armed
    assert texts[0] == "Preflight Fail: horizontal velocity unstable" and texts[1].startswith("Arming denied")
    ack, out = cmd(v, 2 * S + S // 2, m.MAV_CMD_COMPONENT_ARM_DISARM, 1)
    assert ack.result == m.MAV_RESULT_TEMPORARILY_REJECTED
    assert not any("velocity unstable" in o.text for o in out if o.get_type() == "STATUSTEXT")  # said once
    assert cmd(v, 2 * S + 13 * S // 10, m.MAV_CMD_COMPONENT_ARM_DISARM, 1)[0].result == m.MAV_RESULT_ACCEPTED
    assert Vehicle(1).params["SIM_ARM_UNSTABLE_S"] == 0.0  # ArduCopter SITL armed at its first try
