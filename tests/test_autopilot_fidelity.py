"""The simulator sends what each autopilot sends, unasked, at the autopilot's times, in frames
as long as the autopilot's; it boots when it is first heard; ArduCopter spools up before it climbs."""

import socket
import time
from collections import Counter
from pathlib import Path

from conftest import HOST, connect, wait_msg
from test_vehicle_core import S, cmd, from_gcs

from sim_vehicles import unasked
from sim_vehicles.modes import PX4
from sim_vehicles.vehicle import Vehicle
from sim_vehicles.wire.codec import FrameCodec
from sim_vehicles.wire.dialect import mavlink as m

ENCODE = FrameCodec(1, 1)


def _fixture_messages(kind: str) -> list:
    """Every ``kind`` message ArduCopter SITL sent in the shipped fixture log."""
    from pymavlink import mavutil

    log = mavutil.mavlink_connection(str(Path(__file__).parent / "fixtures" / "arducopter-sitl-guided-square.tlog"), dialect="ardupilotmega")
    out = []
    while (msg := log.recv_match(type=kind)) is not None:
        out.append(msg)
    log.close()
    return out


def _seen(v, until_s):
    out = v.tick(int(until_s * S))
    return out, Counter(o.get_type() for o in out)


def test_arducopter_says_what_sitl_says_unasked():
    v = Vehicle(1)  # ArduCopter SITL's boot: origin at 18 s, GPS in use (checks, local position) at 41.5 s
    out, kinds = _seen(v, 70)
    texts = [o.text for o in out if o.get_type() == "STATUSTEXT"]
    assert texts[:3] == ["Barometer 1 calibration complete", "Barometer 2 calibration complete", "ArduPilot Ready"]
    assert "EKF3 IMU0 origin set" in texts and "EKF3 IMU0 is using GPS" in texts and "Field Elevation Set: 584m" in texts
    params = [o.param_id for o in out if o.get_type() == "PARAM_VALUE"]
    assert params.count("STAT_RUNTIME") == 2 and params.count("BARO1_GND_PRESS") == 2 and "INS_GYROFFS_X" in params
    assert len(params) == 6 + 14 + 1 + 2 + 2  # boot, gyro calibration, EKF source, origin's pressure, the runtime twice
    assert kinds["TIMESYNC"] == 7 and kinds["HOME_POSITION"] == 1 and kinds["GPS_GLOBAL_ORIGIN"] == 1  # every 10 s; the origin
    assert "LOCAL_POSITION_NED" not in kinds  # none streams unasked
    syncs = [o for o in out if o.get_type() == "TIMESYNC"]
    assert syncs[0].tc1 == 0 and syncs[1].ts1 - syncs[0].ts1 == 10_000_000_000  # requests, 10 s apart in ns
    stat = [o for o in out if o.get_type() == "PARAM_VALUE" and o.param_id == "STAT_RUNTIME"]
    assert [p.param_value for p in stat] == [28.0, 58.0]
    # arming sets home again: HOME_POSITION and GPS_GLOBAL_ORIGIN once more
    v.receive(from_gcs(m.MAVLink_command_long_message(1, 1, m.MAV_CMD_DO_SET_MODE, 0, 1, 4, 0, 0, 0, 0, 0)), 70 * S)
    ack, at_arm = cmd(v, 70 * S, m.MAV_CMD_COMPONENT_ARM_DISARM, 1)
    assert ack.result == m.MAV_RESULT_ACCEPTED
    later, _ = _seen(v, 71)
    kinds = Counter(o.get_type() for o in at_arm + later)
    assert kinds["HOME_POSITION"] == 1 and kinds["GPS_GLOBAL_ORIGIN"] == 1


def test_px4_says_what_sitl_says_unasked():
    v = Vehicle(1, flavour=PX4)
    out, kinds = _seen(v, 40)
    first = min(o.time_boot_ms for o in out if o.get_type() == "LOCAL_POSITION_NED")
    assert 1900 <= first < 2000  # SIH's local estimate, 1.9 s after boot (the global one waits for GPS)
    hb = [o for o in out if o.get_type() == "HEARTBEAT"]
    assert len(hb) == 38  # from 2.76 s: PX4's MAVLink instance starts at 1.76 s, and streams before its first heartbeat
    assert kinds["MISSION_CURRENT"] == 39 and kinds["EVENT"] == 19 and kinds["CURRENT_EVENT_SEQUENCE"] == 13
    assert "STATUSTEXT" not in kinds and "PARAM_VALUE" not in kinds  # ArduPilot's, not PX4's
    # an event and its sequence are upstream MAVLink's, framed with its CRC_EXTRA: the twin's codec checks them
    rx = FrameCodec(255, 190, keep_unknown=True)
    ev = next(o for o in out if o.get_type() == "EVENT")
    (got,) = rx.decode(ENCODE.encode(ev))
    assert got.get_type() == "UNKNOWN_410" and rx.rejects.total == 0


def test_frames_are_as_long_as_the_autopilots():
    v = Vehicle(1, params={"SIM_LOCAL_POS_S": 1.0})
    cmd(v, 0, m.MAV_CMD_SET_MESSAGE_INTERVAL, m.MAVLINK_MSG_ID_LOCAL_POSITION_NED, 200_000)
    cmd(v, 0, m.MAV_CMD_SET_MESSAGE_INTERVAL, m.MAVLINK_MSG_ID_BATTERY_STATUS, 1_000_000)
    cmd(v, 0, m.MAV_CMD_SET_MESSAGE_INTERVAL, m.MAVLINK_MSG_ID_GLOBAL_POSITION_INT, 1_000_000)
    out, _ = _seen(v, 20)
    size = {k: {len(ENCODE.encode(o)) for o in out if o.get_type() == k} for k in ("LOCAL_POSITION_NED", "BATTERY_STATUS", "GLOBAL_POSITION_INT")}
    # ArduCopter SITL's: a hovering estimate is never exactly 0 (40 and 40 B, no trailing zeros
    # trimmed; GLOBAL_POSITION_INT's last fields are vz and the heading, whose high byte is 0
    # within 2.56 deg of north and which is 0 itself within 0.005 deg, as SITL's is there too),
    # and BATTERY_STATUS carries its charge state (53 B)
    assert size["LOCAL_POSITION_NED"] == {40} and size["BATTERY_STATUS"] == {53}, size
    sitl = Counter(len(o.get_msgbuf()) for o in _fixture_messages("GLOBAL_POSITION_INT"))
    sim = Counter(len(ENCODE.encode(o)) for o in out if o.get_type() == "GLOBAL_POSITION_INT")
    assert sitl.most_common(1)[0][0] == 40 and 40 in sim and set(sim) <= set(sitl), (sim, sitl)
    still = Vehicle(1, params={"SIM_LOCAL_POS_S": 1.0, "SIM_VEL_NOISE": 0.0})  # no estimate error: the frame is trimmed
    cmd(still, 0, m.MAV_CMD_SET_MESSAGE_INTERVAL, m.MAVLINK_MSG_ID_LOCAL_POSITION_NED, 200_000)
    out, _ = _seen(still, 5)
    # at rest on the ground, all zeros after time_boot_ms's two bytes (1-5 s): 12 B of frame + 2
    assert {len(ENCODE.encode(o)) for o in out if o.get_type() == "LOCAL_POSITION_NED"} == {14}


def test_arducopter_spools_up_before_it_climbs():
    v = Vehicle(1, params={"SIM_EKF_ORIGIN_S": 1, "SIM_PREARM_S": 2, "SIM_LOCAL_POS_S": 1})
    v.tick(3 * S)
    cmd(v, 3 * S, m.MAV_CMD_DO_SET_MODE, 1, 4)
    cmd(v, 3 * S, m.MAV_CMD_COMPONENT_ARM_DISARM, 1)
    cmd(v, 3 * S, m.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, 0, 0, 0, 5)
    delay, spool = v.params["SIM_TKOFF_DELAY_S"], v.params["MOT_SPOOL_TIME"]
    assert (delay, spool) == (3.4, 0.7)  # ArduCopter 4.5.2 SITL's: 0 A for 2.6 s after the ACK, then 0.7 s up to hover current
    v.tick(3 * S + int((delay - spool - 0.1) * S))
    assert v.state.z == 0.0 and v.power_w == 0.0  # on the ground, the motors idling (SITL: 0 A)
    v.tick(3 * S + int((delay - 0.2) * S))
    assert v.state.z == 0.0 and 0.5 * 355.2 < v.power_w < 355.2  # still on the ground, spooling up to hover power
    v.tick(3 * S + int((delay + 1.5) * S))
    assert -v.state.z > 0.3 and v.power_w > 300  # climbing, at hover power and more
    v.tick(20 * S)
    assert abs(-v.state.z - 5.0) < 0.05  # and no overshoot of the takeoff altitude beyond it


def test_a_fleet_boots_when_it_is_first_heard(fleet_factory):
    fleet = fleet_factory(1, "--speedup", "20", "--param", "SIM_EKF_ORIGIN_S=18,SIM_PREARM_S=41.5,SIM_LOCAL_POS_S=41.5")
    time.sleep(1.5)  # 30 s at 20x: nobody is listening, so nothing of the boot has happened yet
    conn = connect(fleet.url(1))
    texts = []
    deadline = time.monotonic() + 5
    while time.monotonic() < deadline and len(texts) < 3:
        msg = conn.recv_match(type=["STATUSTEXT", "SYSTEM_TIME"], blocking=True, timeout=0.5)
        if msg is not None and msg.get_type() == "STATUSTEXT":
            texts.append(msg.text)
    said_at_boot = {e.arg for e in unasked.ARDUPILOT if e.trigger == unasked.BOOT and e.kind == "text" and e.after_s < 4.0}
    assert texts and set(texts) <= said_at_boot, texts  # the boot's first words (< 4 s in, 30 s later): it booted on contact
    conn.mav.command_long_send(1, 1, m.MAV_CMD_REQUEST_MESSAGE, 0, m.MAVLINK_MSG_ID_SYSTEM_TIME, 0, 0, 0, 0, 0, 0)
    st = wait_msg(conn, "SYSTEM_TIME")
    assert st.time_boot_ms < 15_000 and abs(st.time_unix_usec / 1e6 - time.time()) < 60  # young, and its epoch is now


def test_with_out_the_boot_streams_from_launch(fleet_factory):
    rx = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    rx.bind((HOST, 0))
    rx.settimeout(3.0)
    port = rx.getsockname()[1]
    fleet_factory(1, "--speedup", "5", "--gcs", f"udpout:{HOST}:{port}")  # SITL's serial port: streams from its boot
    codec = FrameCodec(255, 190)
    data, _ = rx.recvfrom(65536)
    first = codec.decode(data)
    assert first and first[0].get_type() in ("HEARTBEAT", "STATUSTEXT", "PARAM_VALUE")
    rx.close()
