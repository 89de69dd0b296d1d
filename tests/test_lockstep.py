"""Lockstep: the trainer advances simulated time over MAVLink; same seed, same bytes."""

import math
import socket
import time

from conftest import HOST, command, mavutil, wait_msg

from sim_vehicles import response
from sim_vehicles.params import ParamTable
from sim_vehicles.wire.codec import FrameCodec
from sim_vehicles.wire.dialect import CMD_LOCKSTEP_ADVANCE, SIM_COMPID, SIM_SYSID

m = mavutil.mavlink


def advance(clock, dt_ms: float):
    clock.mav.command_long_send(SIM_SYSID, SIM_COMPID, CMD_LOCKSTEP_ADVANCE, 0, dt_ms, 0, 0, 0, 0, 0, 0)
    return wait_msg(clock, "COMMAND_ACK", 5, lambda a: a.command == CMD_LOCKSTEP_ADVANCE)


def test_time_moves_only_on_advance(fleet_factory):
    fleet = fleet_factory(2, "--lockstep")
    clock = mavutil.mavlink_connection(f"udpout:{HOST}:{fleet.clock_port}", source_system=255)
    veh = mavutil.mavlink_connection(fleet.url(1), source_system=255)
    veh.mav.heartbeat_send(6, 8, 0, 0, 0)
    ack = advance(clock, 0)
    assert ack.result == 0 and ack.result_param2 == 0
    # heartbeat due at t=0 arrives on the first advance; nothing else while time stands
    wait_msg(veh, "HEARTBEAT")
    time.sleep(1.5)
    assert veh.recv_match(type="HEARTBEAT", blocking=False) is None
    ack = advance(clock, 2500)
    assert ack.result_param2 == 2500
    hbs = []
    while (hb := veh.recv_match(type="HEARTBEAT", blocking=True, timeout=0.5)) is not None:
        hbs.append(hb)
    assert len(hbs) == 2  # t = 1 s and 2 s


def test_slot_telemetry_reaches_slot_end(fleet_factory):
    fleet = fleet_factory(1, "--lockstep")
    clock = mavutil.mavlink_connection(f"udpout:{HOST}:{fleet.clock_port}", source_system=255)
    veh = mavutil.mavlink_connection(fleet.url(1), source_system=255)
    veh.mav.heartbeat_send(6, 8, 0, 0, 0)
    advance(clock, 0)
    assert command(veh, m.MAV_CMD_SET_MESSAGE_INTERVAL, m.MAVLINK_MSG_ID_LOCAL_POSITION_NED, 1_000_000).result == 0
    advance(clock, 3000)
    for slot_end in (4000, 5000, 6000):
        assert advance(clock, 1000).result_param2 == slot_end
        pos = wait_msg(veh, "LOCAL_POSITION_NED", 2, lambda p: p.time_boot_ms >= slot_end)
        assert pos.time_boot_ms == slot_end


def test_bad_advance_denied(fleet_factory):
    fleet = fleet_factory(1, "--lockstep")
    clock = mavutil.mavlink_connection(f"udpout:{HOST}:{fleet.clock_port}", source_system=255)
    for bad in (math.nan, -5.0, 1e9, math.inf):
        ack = advance(clock, bad)
        assert ack.result == m.MAV_RESULT_DENIED and ack.result_param2 == 0
    clock.mav.command_long_send(SIM_SYSID, SIM_COMPID, m.MAV_CMD_DO_SET_MODE, 0, 1, 4, 0, 0, 0, 0, 0)
    ack = wait_msg(clock, "COMMAND_ACK", cond=lambda a: a.command == m.MAV_CMD_DO_SET_MODE)
    assert ack.result == m.MAV_RESULT_UNSUPPORTED


def _scripted_flight(fleet, slots: int = 20) -> list[bytes]:
    """Fly a fixed script in lockstep and return every datagram the vehicle sent, in order.

    The client does not wait for set-point effects: the advance is a barrier, so a frame
    sent before it is applied before the step.
    """
    gcs = FrameCodec(255, 190)
    veh = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    clk = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    veh.bind((HOST, 0))
    clk.bind((HOST, 0))
    vaddr, caddr = (HOST, fleet.base_port), (HOST, fleet.clock_port)
    got: list[bytes] = []

    def send(msg):
        veh.sendto(gcs.encode(msg), vaddr)

    def step(dt_ms):
        clk.sendto(gcs.encode(m.MAVLink_command_long_message(SIM_SYSID, SIM_COMPID, CMD_LOCKSTEP_ADVANCE, 0, dt_ms, 0, 0, 0, 0, 0, 0)), caddr)
        clk.settimeout(5)
        clk.recvfrom(2048)
        # the vehicle's datagrams for the slot were sent before the ACK
        veh.settimeout(0.05)
        while True:
            try:
                got.append(veh.recvfrom(4096)[0])
            except socket.timeout:
                break

    send(m.MAVLink_heartbeat_message(6, 8, 0, 0, 0, 3))
    for msg_id in (m.MAVLINK_MSG_ID_LOCAL_POSITION_NED, m.MAVLINK_MSG_ID_GPS_RAW_INT, m.MAVLINK_MSG_ID_BATTERY_STATUS):
        send(m.MAVLink_command_long_message(1, 1, m.MAV_CMD_SET_MESSAGE_INTERVAL, 0, msg_id, 250_000, 0, 0, 0, 0, 0))
    send(m.MAVLink_command_long_message(1, 1, m.MAV_CMD_DO_SET_MODE, 0, 1, 4, 0, 0, 0, 0, 0))
    step(3000)
    send(m.MAVLink_command_long_message(1, 1, m.MAV_CMD_COMPONENT_ARM_DISARM, 0, 1, 0, 0, 0, 0, 0, 0))
    send(m.MAVLink_command_long_message(1, 1, m.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, 0, 0, 0, 0, 5))
    step(5000)
    for i in range(slots):
        heading = (i // 5) % 4
        vx, vy = [(8, 0), (0, 8), (-8, 0), (0, -8)][heading]
        send(m.MAVLink_set_position_target_local_ned_message(0, 1, 1, 1, 0x0DC7, 0, 0, 0, vx, vy, 0, 0, 0, 0, 0, 0))
        step(1000)
    veh.close()
    clk.close()
    return got


def test_same_seed_gives_byte_identical_telemetry(fleet_factory):
    a = _scripted_flight(fleet_factory(1, "--lockstep", "--seed", "7"))
    # how the fleet waits (polling first, or asleep at once) changes no byte
    b = _scripted_flight(fleet_factory(1, "--lockstep", "--seed", "7", "--spin-us", "0"))
    c = _scripted_flight(fleet_factory(1, "--lockstep", "--seed", "8"))
    codec = FrameCodec(255, 190)
    frames = [x for d in a for x in codec.decode(d)]
    assert len(frames) > 100  # counted in frames: due frames share a datagram
    assert a == b
    assert a != c  # GPS noise follows the seed
    # and the square was really flown at 5 m: legs of 5 s at 8 m/s set-points, each at least what
    # the guided response (S-curve rise, lag) leaves of 40 m
    track = [x for x in frames if x.get_type() == "LOCAL_POSITION_NED"]
    r = response.for_flavour(ParamTable(), False)
    leg = 8.0 * (5.0 - response.lost_time_s(r.accel_xy, r.jerk_xy, r.lag_s, 8.0))
    assert max(p.x for p in track) > leg and max(p.y for p in track) > leg
    assert track[-1].z < -4.5


def test_past_250_vehicles_a_second_fleet_shares_the_clock(fleet_factory):
    """Vehicle 251 is system 1 of fleet 2, on the next port, and its time moves with the one clock."""
    fleet = fleet_factory(252, "--lockstep")
    assert "252 ardupilot vehicles in 2 fleets of up to 250 system ids" in fleet.banner
    clock = mavutil.mavlink_connection(f"udpout:{HOST}:{fleet.clock_port}", source_system=255)
    seen = {}
    for k in (250, 251, 252):
        conn = mavutil.mavlink_connection(fleet.url(k), source_system=255)
        conn.mav.heartbeat_send(6, 8, 0, 0, 0)
        seen[k] = conn
    advance(clock, 0)
    assert advance(clock, 1000).result_param2 == 1000
    for k, sysid in ((250, 250), (251, 1), (252, 2)):
        hb = wait_msg(seen[k], "HEARTBEAT", cond=lambda h: h.get_srcComponent() == 1)
        assert hb.get_srcSystem() == sysid
    summary = fleet.stop()
    places = [(v["fleet"], v["sysid"]) for v in summary["vehicles"]]
    assert places[249] == (1, 250) and places[250:] == [(2, 1), (2, 2)]
