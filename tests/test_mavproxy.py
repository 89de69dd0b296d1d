"""MAVProxy, an independent ground station, flies a 3-vehicle fleet headless from stdin."""

import os
import time

from conftest import HOST, free_port
from mavproxy_client import MavProxy, needs_mavproxy

from sim_vehicles.params import FLAVOUR_SPECS

os.environ.setdefault("MAVLINK20", "1")
from pymavlink import mavutil  # noqa: E402

pytestmark = needs_mavproxy


def test_mavproxy_flies_the_fleet(fleet_factory, tmp_path):
    port = free_port()
    fleet = fleet_factory(3, "--gcs", f"udpout:{HOST}:{port}")
    mp = MavProxy(f"udpin:{HOST}:{port}", tmp_path)
    try:
        for k in (1, 2, 3):
            mp.expect(f"Detected vehicle {k}:1")
        mp.expect(f"Received {len(FLAVOUR_SPECS['ardupilot'])} parameters")
        # MAVProxy asks every detected vehicle for streams when the rate setting changes
        mp.send("set streamrate 5")
        mp.send("vehicle 2")
        mp.expect("Set vehicle 2")
        mp.send("mode GUIDED")
        mp.expect("DO_SET_MODE: ACCEPTED")
        # pre-arm checks pass 2 s after boot; retry as a pilot would
        for _ in range(10):
            mp.send("arm throttle")
            line = mp.expect("COMPONENT_ARM_DISARM:")
            if "ACCEPTED" in line:
                break
            time.sleep(0.5)
        mp.expect("ARMED")
        mp.send("takeoff 5")
        mp.expect("NAV_TAKEOFF: ACCEPTED")
        time.sleep(6.0)  # the climb to 5 m, jerk-limited as ArduCopter's (WPNAV_ACCEL_Z, PSC_JERK_Z)
        # SYS_STATUS carries ArduCopter's bits: a geofence present, not enabled, healthy
        # (MAVProxy says "fence present", as it does for ArduCopter, and never "fence breach")
        printed = mp.printed()
        assert "fence present" in printed and not [ln for ln in printed if "breach" in ln], printed
    finally:
        mp.close()
    assert fleet.alive()
    # read MAVProxy's own .tlog back with pymavlink
    log = mavutil.mavlink_connection(str(mp.tlog), dialect="ardupilotmega")
    systems, alts, acks = set(), [], []
    while (msg := log.recv_match()) is not None:
        if msg.get_type() == "HEARTBEAT" and msg.get_srcComponent() == 1:
            systems.add(msg.get_srcSystem())
        elif msg.get_type() == "GLOBAL_POSITION_INT" and msg.get_srcSystem() == 2:
            alts.append(msg.relative_alt / 1000)
        elif msg.get_type() == "COMMAND_ACK" and msg.get_srcSystem() == 2:
            acks.append((msg.command, msg.result))
    assert systems == {1, 2, 3}
    assert max(alts) > 4.5  # vehicle 2 climbed to the 5 m takeoff altitude
    assert (mavutil.mavlink.MAV_CMD_NAV_TAKEOFF, 0) in acks
    # the MAVProxy-written log replays: same vehicles, the climb, no bytes skipped
    from mavtwin.model.scenario import load
    from mavtwin.tlog.replay import summarise
    from sim_vehicles.wire.tlog_read import read

    replayed, _, _ = summarise(read(mp.tlog), load("paper"))
    assert replayed["skipped"] == [] and replayed["frames"] > 100
    by_id = {v["sysid"]: v for v in replayed["vehicles"]}
    assert set(by_id) == {1, 2, 3} and by_id[2]["max_alt_m"] > 4.5
    assert by_id[2]["to_vehicle"]["by_type"]["COMMAND_LONG"] >= 3  # mode, arm, takeoff from MAVProxy
