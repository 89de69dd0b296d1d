"""The twin and the simulator against real autopilot SITL, run where one is built (a check of
one's own, not CI's): MAVTWIN_ARDUCOPTER names ArduCopter's ``build/sitl/bin/arducopter``,
MAVTWIN_PX4 names PX4's ``build/px4_sitl_default/bin/px4`` (the SIH quad needs no other
simulator). Each runs in a private network namespace (``unshare -rn``), so the autopilots'
every-interface sockets reach nothing, and skips, saying why, where its binary is not named.

The parity tests hold the simulator's defaults to what they were fitted to (docs/parity.md);
their bounds are what the fit achieves at speedup 5 on a 2-core machine, named one by one. They
are ``slow``: ``MAVTWIN_ARDUCOPTER=... scripts/test.sh -m slow tests/test_sitl.py``."""

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
ARDUCOPTER = os.environ.get("MAVTWIN_ARDUCOPTER")
PX4 = os.environ.get("MAVTWIN_PX4")
needs_arducopter = pytest.mark.skipif(
    not ARDUCOPTER, reason="MAVTWIN_ARDUCOPTER does not name an ArduCopter SITL binary (build/sitl/bin/arducopter)")
needs_px4 = pytest.mark.skipif(not PX4, reason="MAVTWIN_PX4 does not name a PX4 SITL binary (build/px4_sitl_default/bin/px4)")


def _in_namespace(script: str, timeout: float) -> subprocess.CompletedProcess:
    if shutil.which("unshare") is None:
        pytest.skip("no unshare: the SITL tests need a private network namespace")
    return subprocess.run(["unshare", "-rn", "bash", "-c", "ip link set lo up && " + script], capture_output=True, text=True,
                          timeout=timeout, cwd=ROOT)


def _last_json(r: subprocess.CompletedProcess) -> dict:
    lines = r.stdout.strip().splitlines()
    assert lines, r.stderr[-2000:]
    return json.loads(lines[-1])


def _within(a: float, b: float, rel: float) -> bool:
    return abs(b - a) <= rel * abs(a)


def _fly_beside(start: str, url: str, tmp_path: Path) -> dict:
    """``scripts/fly_sitl.py URL`` while the autopilot that ``start`` launches (as $ap) runs; it
    must not outlive the test (PX4 holds /tmp/px4_lock-0 while it lives)."""
    script = (f"{start} & ap=$!; sleep 2; cd {ROOT} && {sys.executable} scripts/fly_sitl.py {url} --log {tmp_path}; rc=$?; "
              "kill $ap; sleep 1; kill -9 $ap 2>/dev/null; exit $rc")
    r = _in_namespace(script, timeout=400)
    out = _last_json(r)
    assert r.returncode == 0, out
    return out


@needs_px4
def test_the_twin_flies_px4_sitl_in_offboard(tmp_path):
    build = Path(PX4).resolve().parents[1]
    home = tmp_path / "home"
    home.mkdir()
    # from its rootfs with PX4_SIMULATOR set, as PX4's `make px4_sitl sihsim_quadx` runs it, at 5x.
    # (On this loaded 2-core machine SIH's sensors sometimes time out, "No valid data from Baro 0 /
    # Compass 0", and PX4 refuses to arm: the test then fails with PX4's own words)
    out = _fly_beside(f"cd {build}/rootfs && rm -f parameters*.bson; HOME={home} PX4_SIM_MODEL=sihsim_quadx PX4_SIMULATOR=sihsim "
                      f"PX4_SIM_SPEED_FACTOR=5 ../bin/px4 -d > {tmp_path}/px4.log 2>&1", "udpin:127.0.0.1:14540", tmp_path)
    assert out["autopilots"] == ["PX4"] and out["guided_throughout"] == [True]
    assert out["moved_north_m"][0] > 10.0  # 10 slots at 2 m/s: PX4 lags its set-point, but flies it
    assert out["home_error_m"][0] < 1.0
    # SIH reports no energy counter, no current and no capacity: estimated from the airframe's model, and said so
    assert out["energy_source"] == ["model"] and out["costs"]["slots"]["energy_j"] > 0
    assert out["staleness"]["lost_frames"] == [0]  # PX4's upstream-only ids are counted as received, not as gaps


@needs_arducopter
def test_the_twin_flies_arducopter_sitl_in_guided(tmp_path):
    parm = Path(ARDUCOPTER).resolve().parents[3] / "Tools" / "autotest" / "default_params" / "copter.parm"
    out = _fly_beside(f"cd {tmp_path} && {ARDUCOPTER} --model quad --speedup 5 --defaults {parm} -I0 --sysid 1 -w "
                      "--serial0 udpclient:127.0.0.1:14550 > sitl.log 2>&1", "udpin:127.0.0.1:14550", tmp_path)
    assert out["autopilots"] == ["ArduPilot"] and out["guided_throughout"] == [True]
    assert 15.0 < out["moved_north_m"][0] < 20.0  # 10 slots at 2 m/s, less the acceleration
    assert out["home_error_m"][0] < 1.0
    assert out["energy_source"] == ["counter"] and out["staleness"]["lost_frames"] == [0]


def _parity(flag: str, binary: str, tmp_path: Path, *extra: str) -> tuple[dict, dict]:
    r = _in_namespace(f"{sys.executable} scripts/parity.py {flag} {binary} --speedup 5 --log {tmp_path} --json {' '.join(extra)}",
                      timeout=1500)
    assert r.returncode == 0, r.stderr[-3000:]
    out = _last_json(r)
    print(json.dumps(out, indent=1))
    ap, sim = out["autopilot"], out["sim"]
    assert "eval_error" not in ap and "eval_error" not in sim, (ap.get("eval_error"), sim.get("eval_error"))
    return ap, sim


@pytest.mark.slow  # two flights, two evaluations: about 5 min
@needs_arducopter
def test_the_simulator_flies_streams_and_spends_like_arducopter_sitl(tmp_path):
    ap, sim = _parity("--arducopter", ARDUCOPTER, tmp_path)
    assert ap["autopilot"] == "ArduPilot" and sim["autopilot"] == "sim (ardupilot)"
    assert _within(ap["north_10s_m"], sim["north_10s_m"], 0.02)  # the dynamics: 10 s of 2 m/s from a hover
    assert _within(ap["takeoff_s"], sim["takeoff_s"], 0.10)
    assert _within(ap["homing_s"], sim["homing_s"], 0.05)
    assert _within(ap["homing_energy_j"], sim["homing_energy_j"], 0.10)  # (the counter's step is 100 J: 3 % of it)
    assert _within(ap["bring_up_energy_j"], sim["bring_up_energy_j"], 0.05)
    assert _within(ap["bring_up_traffic_b"], sim["bring_up_traffic_b"], 0.10)
    assert _within(ap["slot_traffic_b"], sim["slot_traffic_b"], 0.03)
    assert _within(ap["eval_return"], sim["eval_return"], 0.02)  # the trained policy's R in the physical space
    assert _within(ap["eval_bring_up_traffic_b"], sim["eval_bring_up_traffic_b"], 0.10)
    assert _within(ap["eval_slot_traffic_b"], sim["eval_slot_traffic_b"], 0.05)
    assert _within(ap["eval_slot_energy_j"], sim["eval_slot_energy_j"], 0.05)
    # a known gap (docs/parity.md): ArduCopter settles home 0.3-0.4 m off, the simulator 0.1 m
    assert ap["home_error_m"] < 1.0 and sim["home_error_m"] < 1.0
    assert ap["lost_frames"] == sim["lost_frames"] == 0 and ap["energy_source"] == sim["energy_source"] == "counter"


@pytest.mark.slow  # two flights, two evaluations, two MAVSDK flights: about 7 min
@needs_px4
def test_the_simulator_flies_streams_and_spends_like_px4_sitl(tmp_path):
    ap, sim = _parity("--px4", PX4, tmp_path, "--mavsdk")
    assert ap["autopilot"] == "PX4" and sim["autopilot"] == "sim (px4)"
    assert ap["lost_frames"] == sim["lost_frames"] == 0 and ap["eval_lost_frames"] == sim["eval_lost_frames"] == 0
    assert ap["energy_source"] == sim["energy_source"] == "model"  # SIH reports volts and % only: estimated on both
    assert _within(ap["eval_return"], sim["eval_return"], 0.02)
    # a known gap (docs/parity.md): these are what the px4 flavour achieves, not the 2-10 % it is
    # after. PX4 SITL's own spread at 5x on 2 cores is wide (the 10 s leg: 14.7-16.6 m over runs,
    # homing 8.8-13.8 s), and it flies MAVSDK's offboard start more slowly than the twin's
    assert _within(ap["north_10s_m"], sim["north_10s_m"], 0.15)
    # (PX4 SITL's own takeoff here: 9.76-10.67 s; MAVSDK's 8.55-9.55 s)
    assert _within(ap["takeoff_s"], sim["takeoff_s"], 0.20) and _within(ap["mavsdk_takeoff_s"], sim["mavsdk_takeoff_s"], 0.15)
    assert _within(ap["mavsdk_leg_m"], sim["mavsdk_leg_m"], 0.20)
    assert _within(ap["bring_up_traffic_b"], sim["bring_up_traffic_b"], 0.20)
    assert _within(ap["slot_traffic_b"], sim["slot_traffic_b"], 0.10) and _within(ap["eval_slot_traffic_b"], sim["eval_slot_traffic_b"], 0.10)
