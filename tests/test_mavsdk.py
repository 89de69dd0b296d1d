"""MAVSDK 4.x (its own C++ MAVLink stack) sees every vehicle, reads position, arms, takes off."""

import sys
import time
from pathlib import Path

import pytest
from conftest import HOST, free_port
from mavsdk import ComponentType, Configuration, Mavsdk
from mavsdk.plugins.action import Action
from mavsdk.plugins.telemetry import Telemetry

SCRIPT = Path(__file__).resolve().parents[1] / "scripts" / "mavsdk_offboard.py"
sys.path.insert(0, str(SCRIPT.parent))
from mavsdk_offboard import retry as _retry  # noqa: E402  (the script's MAVSDK retry, one copy)


def _ground_station(port: int, systems: int) -> Mavsdk:
    """MAVSDK listening on udpin, once it has seen ``systems`` vehicles (the caller destroys it)."""
    sdk = Mavsdk(Configuration.create_with_component_type(ComponentType.GROUND_STATION))
    sdk.add_any_connection(f"udpin://{HOST}:{port}")
    deadline = time.monotonic() + 15
    while sdk.system_count() < systems and time.monotonic() < deadline:
        time.sleep(0.1)
    return sdk


def test_mavsdk_sees_fleet_and_flies(fleet_factory):
    port = free_port()
    fleet = fleet_factory(3, "--gcs", f"udpout:{HOST}:{port}")
    sdk = _ground_station(port, 3)
    try:
        systems = {s.get_system_id(): s for s in sdk.get_systems()}
        assert sorted(systems) == [1, 2, 3]
        tels = {k: Telemetry(s) for k, s in systems.items()}
        for tel in tels.values():
            _retry(lambda: tel.set_rate_position(5.0))
        time.sleep(3.0)  # past the 2 s position-estimate delay
        for tel in tels.values():
            pos = tel.position()
            assert abs(pos.latitude_deg - (-35.363262)) < 1e-5 and abs(pos.longitude_deg - 149.165237) < 1e-5
            assert abs(pos.relative_altitude_m) < 0.1
        action = Action(systems[2])
        _retry(action.arm)
        _retry(lambda: action.set_takeoff_altitude(5.0))
        _retry(action.takeoff)
        deadline = time.monotonic() + 15
        while tels[2].position().relative_altitude_m < 4.5 and time.monotonic() < deadline:
            time.sleep(0.2)
        assert tels[2].position().relative_altitude_m > 4.5
        assert tels[2].armed() and tels[2].in_air()
        assert tels[1].position().relative_altitude_m < 0.1  # only vehicle 2 was commanded
    finally:
        sdk.destroy()
    assert fleet.alive()


def test_mavsdk_health_follows_the_estimate(fleet_factory):
    """set_rate_health asks for SYS_STATUS and EKF_STATUS_REPORT, as on ArduCopter; health turns
    all-OK once the estimate and the pre-arm checks are good, and not before."""
    import math

    port = free_port()
    # a late estimate (4 s) and pre-arm (6 s) leave a window to see health not yet OK
    fleet_factory(1, "--gcs", f"udpout:{HOST}:{port}", "--param", "SIM_EKF_ORIGIN_S=4,SIM_PREARM_S=6,SIM_LOCAL_POS_S=6")
    sdk = _ground_station(port, 1)
    try:
        tel = Telemetry(sdk.get_systems()[0])
        t0 = time.monotonic()
        tel.set_rate_health(2.0)  # refused before: "message 193 is not streamed"
        time.sleep(1.0)
        early = tel.health()
        assert not tel.health_all_ok() and not early.is_global_position_ok and not early.is_armable
        assert math.isnan(tel.position().latitude_deg)  # no position stream asked for: NaN, as on ArduCopter
        first = {}
        while "all_ok" not in first and time.monotonic() - t0 < 20:
            if tel.health().is_armable:
                first.setdefault("armable", time.monotonic())
            if tel.health_all_ok():
                first.setdefault("all_ok", time.monotonic())
            time.sleep(0.1)
        # as on ArduCopter: armable (the pre-arm bit) first, all OK once the EKF uses GPS
        assert first["armable"] < first["all_ok"], first
        h = tel.health()
        assert tel.health_all_ok() and h.is_armable and h.is_global_position_ok and h.is_local_position_ok, {k: getattr(h, k) for k in dir(h) if k.startswith("is_")}
        assert time.monotonic() - t0 > 2.0  # it waited for the estimate and the checks
    finally:
        sdk.destroy()


@pytest.mark.slow  # 18 s; the PX4 flavour stays in the default run through tests/test_px4_twin.py
def test_mavsdk_offboard_script_flies_the_px4_flavour(fleet_factory):
    """The MAVSDK script PX4 users run first (scripts/mavsdk_offboard.py), unchanged, against
    ``--flavour px4``: health, arm (NaN parameters), MIS_TAKEOFF_ALT, OFFBOARD, land, disarm."""
    import json
    import subprocess

    port = free_port()
    # a quicker takeoff ramp and landing keep the suite short (tests/test_px4_flavour.py times PX4's defaults)
    fleet_factory(1, "--flavour", "px4", "--gcs", f"udpout:{HOST}:{port}",
                  "--param", "SIM_LAND_DET_S=0.5,MPC_LAND_SPEED=2,COM_DISARM_LAND=1,MPC_TKO_RAMP_T=0.5")
    r = subprocess.run([sys.executable, str(SCRIPT), "--url", f"udpin://{HOST}:{port}", "--timeout", "30", "--settle", "1"],
                       capture_output=True, text=True, timeout=120)
    lines = [json.loads(x) for x in r.stdout.splitlines() if x.startswith("{")]
    assert r.returncode == 0, r.stdout + r.stderr[-2000:]
    steps = [x["step"] for x in lines if "step" in x]
    assert steps == ["healthy", "armed", "took off", "offboard", "landed"], lines
    out = lines[-1]["summary"]
    assert abs(out["takeoff_alt_m"] - 5.0) <= 0.3  # MAVSDK's set_takeoff_altitude is MIS_TAKEOFF_ALT
    assert out["offboard_mode"] == "OFFBOARD" and 7.0 < out["offboard_north_m"] < 10.5
    assert abs(out["offboard_end_speed_mps"] - 2.0) < 0.3
    assert out["land_disarmed_s"] > out["land_on_ground_s"] > 2.5  # 5 m at 2 m/s, detected, then disarmed (COM_DISARM_LAND)
    assert out["mode_after_landing"] == "HOLD"  # PX4's AUTO.LOITER, as MAVSDK names it
