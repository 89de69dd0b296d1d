"""sim_vehicles over real UDP on 127.0.0.1, driven by pymavlink's mavutil as a ground station."""

import socket
import time

from conftest import HOST, arm_with_retry, command, connect, drain, free_port, latest, mavutil, wait_msg

m = mavutil.mavlink


def test_each_vehicle_on_its_port_with_its_sysid(fleet_factory):
    fleet = fleet_factory(3)
    for k in (1, 2, 3):
        conn = connect(fleet.url(k))
        hb = wait_msg(conn, "HEARTBEAT", cond=lambda h: h.get_srcComponent() == 1)
        assert hb.get_srcSystem() == k
        assert hb.autopilot == m.MAV_AUTOPILOT_ARDUPILOTMEGA and hb.type == m.MAV_TYPE_QUADROTOR
        assert hb.get_header().mlen == 9 and hb.get_msgbuf()[0] == 0xFD  # MAVLink 2 on the wire
        conn.close()


def test_out_streams_whole_fleet_to_one_gcs(fleet_factory):
    port = free_port()
    gcs = mavutil.mavlink_connection(f"udpin:{HOST}:{port}", source_system=255)
    fleet = fleet_factory(3, "--gcs", f"udpout:{HOST}:{port}")
    seen = set()
    deadline = time.monotonic() + 5
    while len(seen) < 3 and time.monotonic() < deadline:
        hb = gcs.recv_match(type="HEARTBEAT", blocking=True, timeout=1)
        if hb:
            seen.add(hb.get_srcSystem())
    assert seen == {1, 2, 3}
    # the GCS can answer through the same socket and command a vehicle
    gcs.target_system = 2
    gcs.mav.command_long_send(2, 1, m.MAV_CMD_DO_SET_MODE, 0, 1, 4, 0, 0, 0, 0, 0)
    ack = wait_msg(gcs, "COMMAND_ACK", cond=lambda a: a.get_srcSystem() == 2)
    assert ack.result == m.MAV_RESULT_ACCEPTED
    gcs.close()


def test_message_interval_rate_in_vehicle_time(fleet_factory):
    fleet = fleet_factory(1)
    conn = connect(fleet.url(1))
    assert command(conn, m.MAV_CMD_SET_MESSAGE_INTERVAL, m.MAVLINK_MSG_ID_ATTITUDE, 50_000).result == 0
    stamps = [wait_msg(conn, "ATTITUDE").time_boot_ms]
    t0 = time.monotonic()
    while time.monotonic() - t0 < 2.0:
        if (a := conn.recv_match(type="ATTITUDE", blocking=True, timeout=0.5)) is not None:
            stamps.append(a.time_boot_ms)
    # 20 Hz on the vehicle's own clock (a vehicle a whole interval late restarts the stream
    # rather than bursting, so a loaded machine may drop a sample, never add one)
    rate = (len(stamps) - 1) / ((stamps[-1] - stamps[0]) / 1000)
    assert len(stamps) > 20 and 19.0 <= rate <= 20.01, rate


def test_request_data_stream_and_stop(fleet_factory):
    fleet = fleet_factory(1)
    conn = connect(fleet.url(1))
    conn.mav.request_data_stream_send(1, 1, m.MAV_DATA_STREAM_POSITION, 10, 1)
    wait_msg(conn, "GLOBAL_POSITION_INT")
    wait_msg(conn, "LOCAL_POSITION_NED", timeout=5)  # after the 2 s position-estimate delay
    conn.mav.request_data_stream_send(1, 1, m.MAV_DATA_STREAM_POSITION, 0, 0)
    time.sleep(0.3)
    drain(conn)
    assert conn.recv_match(type="GLOBAL_POSITION_INT", blocking=True, timeout=0.5) is None


def test_parameter_protocol(fleet_factory):
    fleet = fleet_factory(2)
    conn = connect(fleet.url(2))
    conn.mav.param_request_list_send(2, 1)
    got = {}
    while True:
        p = conn.recv_match(type="PARAM_VALUE", blocking=True, timeout=1)
        if p is None:
            break
        got[p.param_index] = p
    count = next(iter(got.values())).param_count
    assert sorted(got) == list(range(count))
    assert {p.param_id: p.param_value for p in got.values()}["SYSID_THISMAV"] == 2.0
    conn.mav.param_set_send(2, 1, b"WPNAV_SPEED", 700.0, m.MAV_PARAM_TYPE_REAL32)
    echo = wait_msg(conn, "PARAM_VALUE", cond=lambda p: p.param_id == "WPNAV_SPEED")
    assert echo.param_value == 700.0
    conn.mav.param_request_read_send(2, 1, b"WPNAV_SPEED", -1)
    assert wait_msg(conn, "PARAM_VALUE", cond=lambda p: p.param_id == "WPNAV_SPEED").param_value == 700.0


def test_guided_arm_takeoff_velocity_land(fleet_factory):
    fleet = fleet_factory(1, "--speedup", "4")
    conn = connect(fleet.url(1))
    command(conn, m.MAV_CMD_SET_MESSAGE_INTERVAL, m.MAVLINK_MSG_ID_LOCAL_POSITION_NED, 100_000)
    command(conn, m.MAV_CMD_SET_MESSAGE_INTERVAL, m.MAVLINK_MSG_ID_EXTENDED_SYS_STATE, 200_000)
    assert command(conn, m.MAV_CMD_DO_SET_MODE, 1, 4).result == 0
    arm_with_retry(conn)
    assert command(conn, m.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, 0, 0, 0, 5).result == 0
    wait_msg(conn, "LOCAL_POSITION_NED", 10, lambda p: p.z < -4.9)
    for _ in range(12):  # 8 m/s north, re-sent like a GCS does
        conn.mav.set_position_target_local_ned_send(0, 1, 1, m.MAV_FRAME_LOCAL_NED, 0x0DC7, 0, 0, 0, 8, 0, 0, 0, 0, 0, 0, 0)
        time.sleep(0.1)
    pos = latest(conn, "LOCAL_POSITION_NED")
    assert pos.x > 15 and pos.vx > 7
    hb = latest(conn, "HEARTBEAT", cond=lambda h: h.get_srcComponent() == 1)
    assert hb.custom_mode == 4 and hb.base_mode & m.MAV_MODE_FLAG_SAFETY_ARMED
    assert command(conn, m.MAV_CMD_NAV_LAND).result == 0
    ess = wait_msg(conn, "EXTENDED_SYS_STATE", 20, lambda e: e.landed_state == m.MAV_LANDED_STATE_ON_GROUND)
    assert ess is not None
    hb = wait_msg(conn, "HEARTBEAT", 5, lambda h: h.get_srcComponent() == 1 and not h.base_mode & 128)
    assert hb.custom_mode == 9  # LAND, disarmed on touchdown


def test_command_int_and_set_mode_message(fleet_factory):
    fleet = fleet_factory(1)
    conn = connect(fleet.url(1))
    conn.mav.set_mode_send(1, m.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, 4)
    ack = wait_msg(conn, "COMMAND_ACK", cond=lambda a: a.command == m.MAVLINK_MSG_ID_SET_MODE)
    assert ack.result == 0 and ack.target_system == 255
    arm_with_retry(conn)
    conn.mav.command_int_send(1, 1, m.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, m.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, 0, 0, 0, 0, 0, 3.0)
    ack = wait_msg(conn, "COMMAND_ACK", cond=lambda a: a.command == m.MAV_CMD_NAV_TAKEOFF)
    assert ack.result == 0
    conn.mav.command_int_send(1, 1, 0, m.MAV_CMD_DO_SET_SERVO, 0, 0, 1, 1500, 0, 0, 0, 0, 0)
    ack = wait_msg(conn, "COMMAND_ACK", cond=lambda a: a.command == m.MAV_CMD_DO_SET_SERVO)
    assert ack.result == m.MAV_RESULT_UNSUPPORTED


def test_mission_ftp_timesync_version(fleet_factory):
    fleet = fleet_factory(1)
    conn = connect(fleet.url(1))
    conn.mav.mission_request_list_send(1, 1)
    assert wait_msg(conn, "MISSION_COUNT").count == 0
    payload = [0] * 251
    payload[0], payload[3] = 7, 4  # seq 7, OpenFileRO
    conn.mav.file_transfer_protocol_send(0, 1, 1, payload)
    nak = wait_msg(conn, "FILE_TRANSFER_PROTOCOL")
    assert nak.payload[3] == 129 and nak.payload[0] == 8 and nak.payload[5] == 4
    conn.mav.timesync_send(0, 123456789)
    ts = wait_msg(conn, "TIMESYNC", cond=lambda t: t.ts1 == 123456789)
    assert ts.tc1 > 0
    assert command(conn, m.MAV_CMD_REQUEST_MESSAGE, m.MAVLINK_MSG_ID_AUTOPILOT_VERSION).result == 0
    assert wait_msg(conn, "AUTOPILOT_VERSION").capabilities & m.MAV_PROTOCOL_CAPABILITY_MAVLINK2


def test_speedup_runs_vehicle_time_faster(fleet_factory):
    fleet = fleet_factory(1, "--speedup", "10")
    conn = connect(fleet.url(1))
    command(conn, m.MAV_CMD_SET_MESSAGE_INTERVAL, m.MAVLINK_MSG_ID_SYSTEM_TIME, 100_000)
    a = wait_msg(conn, "SYSTEM_TIME")
    t0 = time.monotonic()
    stamps = [a.time_boot_ms]
    while time.monotonic() - t0 < 1.0:
        if (s := conn.recv_match(type="SYSTEM_TIME", blocking=True, timeout=0.5)) is not None:
            stamps.append(s.time_boot_ms)
    # the stream keeps its 10 Hz in vehicle time, which runs 10x the wall: about 100 a second
    assert 9.5 <= (len(stamps) - 1) / ((stamps[-1] - stamps[0]) / 1000) <= 10.01
    ratio = (stamps[-1] - stamps[0]) / 1000 / (time.monotonic() - t0)
    assert 5.0 < ratio < 11.0  # loose on the wall side: a loaded machine delays delivery, not vehicle time


def test_cli_rejects_bad_values_in_one_line():
    import subprocess
    import sys

    for args, word in ((["--count", "0"], "--count"), (["--speedup", "nan"], "--speedup"), (["--gcs", "x"], "--gcs"), (["--out", "udpout:127.0.0.1:1"], "--out is now --gcs"), (["--param", "NOPE=1"], "--param")):
        r = subprocess.run([sys.executable, "-m", "sim_vehicles", *args], capture_output=True, text=True, timeout=30)
        assert r.returncode == 2
        lines = r.stderr.strip().splitlines()
        assert len(lines) == 1 and word in lines[0], r.stderr


def test_port_in_use_is_a_clear_error():
    import subprocess
    import sys

    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    s.bind((HOST, 0))
    port = s.getsockname()[1]
    try:
        r = subprocess.run([sys.executable, "-m", "sim_vehicles", "--base-port", str(port), "--count", "1"], capture_output=True, text=True, timeout=30)
    finally:
        s.close()
    assert r.returncode == 2 and "error" in r.stderr and len(r.stderr.strip().splitlines()) == 1


def test_a_fleet_whose_free_ports_were_taken_meanwhile_launches_on_others(monkeypatch):
    """free_udp_range checks ports, then lets them go: another process may take one before the
    fleet binds it. The launch then tries fresh ports, instead of failing the run."""
    import socket

    import mavtwin.twin.launch as launch

    found, hold = [], socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    real = launch.free_udp_range

    def taken_at_first(n, host=launch.HOST):
        p = real(n, host)
        found.append(p)
        if len(found) == 1:
            hold.bind((host, p))  # taken between the check and the fleet's bind
        return p

    monkeypatch.setattr(launch, "free_udp_range", taken_at_first)
    fleet = launch.FleetProcess(1)
    try:
        assert len(found) == 2 and fleet.base_port == found[1] != found[0]
    finally:
        fleet.stop()
        hold.close()
