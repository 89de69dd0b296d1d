"""Each ground-station link has its own streams, as ArduPilot keeps them per channel: a
watching station changes neither what the twin hears nor what the twin's run costs."""

import json
import socket
import subprocess
import sys
import time

from conftest import HOST, free_port, quick_vehicle
from mavproxy_client import MavProxy, needs_mavproxy
from test_vehicle_core import S, fly_ready, from_gcs

from mavtwin.link.lockstep import LockstepClock
from mavtwin.twin.launch import FleetProcess
from sim_vehicles.wire.codec import FrameCodec
from sim_vehicles.wire.dialect import TYPEMASK_VELOCITY, command_long
from sim_vehicles.wire.dialect import mavlink as m


def kinds(pairs, link):
    return [msg.get_type() for msg, to in pairs if to in (None, link)]


def test_a_stream_asked_on_one_link_is_sent_on_that_link_only():
    v = quick_vehicle(1)
    v.open_link("twin")
    v.open_link("watcher")
    v.tick_links(3 * S)
    v.receive(from_gcs(command_long(1, m.MAV_CMD_SET_MESSAGE_INTERVAL, m.MAVLINK_MSG_ID_ATTITUDE, 100_000)), 3 * S, link="watcher")
    v.receive(from_gcs(m.MAVLink_param_set_message(1, 1, b"RTL_ALT", 2500.0, m.MAV_PARAM_TYPE_REAL32)), 3 * S, link="twin")
    pairs = v.tick_links(4 * S)
    twin, watcher = kinds(pairs, "twin"), kinds(pairs, "watcher")
    assert watcher.count("ATTITUDE") == 10 and "ATTITUDE" not in twin  # the watcher's stream, on its link alone
    assert "COMMAND_ACK" in watcher and "COMMAND_ACK" not in twin  # a reply goes to the link that asked
    assert twin.count("PARAM_VALUE") == watcher.count("PARAM_VALUE") == 1  # a set value is said on every link, as ArduPilot does
    assert twin.count("HEARTBEAT") == watcher.count("HEARTBEAT") == 1  # and the heartbeat, on each link's own beat
    v.close_link("watcher")
    assert "ATTITUDE" not in kinds(v.tick_links(5 * S), "watcher")


def test_another_links_streams_change_nothing_of_the_flight():
    """The integration breaks only where the flight changes: a stream due in between is said
    from a preview, so the state after a minute is the same to the bit."""
    def fly(watched: bool):
        v = quick_vehicle(1)
        now = fly_ready(v)
        for msg_id in (m.MAVLINK_MSG_ID_LOCAL_POSITION_NED, m.MAVLINK_MSG_ID_GLOBAL_POSITION_INT):  # the flying link's own
            v.receive(from_gcs(command_long(1, m.MAV_CMD_SET_MESSAGE_INTERVAL, msg_id, 1_000_000)), now)
        if watched:
            v.receive(from_gcs(m.MAVLink_request_data_stream_message(1, 1, m.MAV_DATA_STREAM_ALL, 7, 1)), now, link="watcher")
        told, codec = [], FrameCodec(1, 1)  # the frames as the flying link gets them, from sequence 0
        for k in range(60):
            t = now + k * S
            vel = (2.0 if (k // 10) % 2 else -1.5, 1.0, 0.0)
            v.receive(from_gcs(m.MAVLink_set_position_target_local_ned_message(
                t // 1000, 1, 1, m.MAV_FRAME_LOCAL_NED, TYPEMASK_VELOCITY, 0, 0, 0, *vel, 0, 0, 0, 0, 0)), t)
            told += [codec.encode(msg) for msg, link in v.tick_links(t) if link != "watcher"]
        return v.state, v.battery, told

    quiet, watched = fly(False), fly(True)
    assert quiet[0] == watched[0] and quiet[1] == watched[1]
    assert len(quiet[2]) > 120 and quiet[2] == watched[2]  # what the flying link was told, frame for frame


@needs_mavproxy
def test_a_watching_ground_station_leaves_the_training_bill_unchanged_to_the_byte(tmp_path):
    """The quickstart's set-up: a lockstep fleet streaming to MAVProxy through --out, which asks
    for every stream group; the twin trains over the same fleet. Priced as if nobody watched."""
    def advance(fleet, ms: int) -> None:
        """Move the lockstep clock by ``ms``, as the twin does (its own sans-IO client)."""
        clock = LockstepClock()
        with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as sock:
            sock.settimeout(5)
            sock.sendto(clock.advance_request(ms), (HOST, fleet.clock_port))
            while not clock.receive_datagram(sock.recv(4096)):
                pass

    def train(watched: bool) -> dict:
        gcs = free_port()
        fleet = FleetProcess(2, "--lockstep", "--gcs", f"udpout:{HOST}:{gcs}")
        mp = None
        try:
            # in both runs, the same vehicle time before training: the fleet's first seconds
            mp = MavProxy(f"udpin:{HOST}:{gcs}", tmp_path) if watched else None
            if mp is not None:
                mp.expect("Waiting for heartbeat")  # bound: it hears what the fleet says from now on
            advance(fleet, 2000)
            if mp is not None:
                mp.expect("Detected vehicle 1:1")
                mp.expect("Detected vehicle 2:1")
                mp.send("set streamrate 10")  # every stream group at 10 Hz, asked on MAVProxy's link
            time.sleep(1.5)  # (wall time: MAVProxy sends its request from its periodic loop)
            advance(fleet, 1000)
            if mp is not None:  # the watcher gets its streams (the twin never asks for ATTITUDE)
                mp.send("status ATTITUDE")
                mp.expect("ATTITUDE {", timeout=10)
            out = tmp_path / ("watched" if watched else "quiet")
            r = subprocess.run([sys.executable, "-m", "mavtwin", "train", "--physical", "2", "--vehicles",
                                f"{fleet.url(1)},{fleet.url(2)}", "--clock", fleet.clock_url, "--steps", "6400", "--n-envs", "64",
                                "--out", str(out)], capture_output=True, text=True, timeout=300)
            assert r.returncode == 0, r.stderr
            return json.loads((out / "result.json").read_text())
        finally:
            if mp is not None:
                mp.close()
            fleet.stop()

    quiet, watched = train(False), train(True)
    assert watched["training_traffic_bytes"] == quiet["training_traffic_bytes"] > 0
    assert watched["training_energy_j"] == quiet["training_energy_j"] > 0
    assert watched["physical_return"] == quiet["physical_return"]
