"""``mavtwin preflight``: a go / no-go table per vehicle, asked over MAVLink without a command
that moves or modes a vehicle, and exit 1 on any no-go."""

import subprocess
import sys

from conftest import command, connect, wait_msg

from mavtwin.link.preflight import PreflightProbe
from sim_vehicles.wire.codec import FrameCodec
from sim_vehicles.wire.dialect import mavlink as m
from sim_vehicles.wire.signing import write_key


def _preflight(*args, timeout=60):
    return subprocess.run([sys.executable, "-m", "mavtwin", "preflight", *args], capture_output=True, text=True, timeout=timeout)


def _rows(out: str) -> dict[tuple[str, str], str]:
    rows = [ln.split(" | ") for ln in out.splitlines() if ln.startswith("| ") and not ln.startswith(("| vehicle |", "| --- |"))]
    return {(r[0].lstrip("| "), r[1]): r[2] for r in rows}


def test_a_ready_mixed_fleet_is_go_on_every_row_and_nothing_was_commanded(fleet_factory):
    fleet = fleet_factory(1)
    px4 = fleet_factory(1, "--flavour", "px4", "--param", "BAT1_CAPACITY=5000")  # (PX4 SITL leaves it unset: below)
    r = _preflight("--vehicles", f"{fleet.urls[0]},{px4.urls[0]}", "--timeout-s", "20")
    assert r.returncode == 0, r.stdout + r.stderr
    rows = _rows(r.stdout)
    names = {"heartbeat", "GPS and EKF", "battery", "fence", "signing", "parameters"}
    assert {c for _, c in rows} == names and set(rows.values()) == {"go"} and len(rows) == 12
    assert "GF_MAX_HOR_DIST" in r.stdout and "FENCE_RADIUS" in r.stdout and "COM_OF_LOSS_T" in r.stdout
    assert r.stdout.strip().splitlines()[-1] == "GO: 2 vehicle(s), 0 no-go row(s)"
    gcs = connect(fleet.urls[0])
    try:  # still on the ground, in its boot mode: preflight armed nothing and switched nothing
        hb = gcs.recv_match(type="HEARTBEAT", blocking=True, timeout=3)
        assert hb.custom_mode == 0 and not hb.base_mode & m.MAV_MODE_FLAG_SAFETY_ARMED
    finally:
        gcs.close()


def test_an_armed_vehicle_one_still_booting_and_a_pack_of_unknown_size_are_no_go(fleet_factory):
    fleet = fleet_factory(1)
    booting = fleet_factory(1, "--param", "SIM_PREARM_S=600,SIM_EKF_ORIGIN_S=600")
    px4 = fleet_factory(1, "--flavour", "px4")
    gcs = connect(fleet.urls[0])
    try:
        for cmd, *p in ((m.MAV_CMD_DO_SET_MODE, 1, 4), (m.MAV_CMD_COMPONENT_ARM_DISARM, 1)):  # once its checks pass
            wait_msg(gcs, "HEARTBEAT", 15, lambda h, cmd=cmd, p=p: command(gcs, cmd, *p).result == 0)
        r = _preflight("--vehicles", f"{fleet.urls[0]},{booting.urls[0]},{px4.urls[0]}", "--timeout-s", "5")
    finally:
        gcs.close()
    assert r.returncode == 1
    rows = _rows(r.stdout)
    assert rows[(fleet.urls[0], "heartbeat")] == "NO-GO" and "ARMED: someone flies it" in r.stdout
    assert rows[(booting.urls[0], "GPS and EKF")] == "NO-GO" and "not yet: a 3D fix, the position estimate" in r.stdout
    assert rows[(px4.urls[0], "battery")] == "NO-GO" and "BAT1_CAPACITY is unset (-1): set the pack's capacity" in r.stdout
    assert r.stdout.strip().splitlines()[-1].startswith("NO-GO: 3 vehicle(s)")


def test_signing_is_go_with_the_fleets_key_and_says_why_not_with_another(tmp_path, fleet_factory):
    key = write_key(tmp_path / "fleet.key")
    other = write_key(tmp_path / "other.key")
    fleet = fleet_factory(1, "--signing-key", str(key))
    good = _preflight("--vehicles", fleet.urls[0], "--signing-key", str(key), "--timeout-s", "20")
    assert good.returncode == 0 and _rows(good.stdout)[(fleet.urls[0], "signing")] == "go", good.stdout
    bad = _preflight("--vehicles", fleet.urls[0], "--signing-key", str(other), "--timeout-s", "3")
    assert bad.returncode == 1 and "a vehicle with another key (or none) may ignore us" in bad.stdout  # the simulator answers no stranger


def test_a_low_pack_and_a_missing_fence_parameter_are_no_go():
    vehicle = FrameCodec(1, 1)
    probe = PreflightProbe("v", reserve_j=25_000.0)

    def hear(msg):
        probe.receive_datagram(vehicle.encode(msg), 0.0)

    hear(m.MAVLink_heartbeat_message(m.MAV_TYPE_QUADROTOR, m.MAV_AUTOPILOT_ARDUPILOTMEGA, 0, 0, 0, 3))
    hear(m.MAVLink_battery_status_message(0, 0, 0, 0, [11100] + [65535] * 9, -1, -1, -1, 5))  # 5 % of the pack
    for name, value in (("BATT_CAPACITY", 3300), ("FENCE_RADIUS", 300), ("FENCE_ALT_MAX", 100), ("FENCE_TYPE", 7),
                        ("FENCE_ACTION", 1)):  # no FENCE_ENABLE: a build without a fence
        hear(m.MAVLink_param_value_message(name.encode(), value, m.MAV_PARAM_TYPE_REAL32, 0, 0))
    checks = {c.name: c for c in probe.checks()}
    assert not checks["battery"].go and "6.6 kJ, reserve 25.0 kJ: below the reserve" in checks["battery"].detail
    assert not checks["fence"].go and "no FENCE_ENABLE" in checks["fence"].detail
    assert not checks["parameters"].go and "no GUID_TIMEOUT" in checks["parameters"].detail
    assert checks["heartbeat"].go and not checks["GPS and EKF"].go  # nothing said of the GPS: not assumed
