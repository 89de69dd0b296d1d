"""`sim-vehicles fit`: learn an airframe from a real flight's log, write a parameter file that
`sim-vehicles --param-file` loads, and fly the fitted simulator over the log's own commands."""

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from sim_vehicles import param_file, response
from sim_vehicles.fit import dynamics, series
from sim_vehicles.params import ParamTable
from sim_vehicles.vehicle import Vehicle
from sim_vehicles.wire.dialect import TYPEMASK_VELOCITY
from sim_vehicles.wire.dialect import mavlink as m
from sim_vehicles.wire.errors import BadValue

FIXTURE = Path(__file__).parent / "fixtures" / "arducopter-sitl-guided-square.tlog"
S = 1_000_000


@pytest.fixture(scope="module")
def fitted(tmp_path_factory):
    out = tmp_path_factory.mktemp("fit") / "square.parm"
    r = subprocess.run([sys.executable, "-m", "sim_vehicles", "fit", str(FIXTURE), "--out", str(out), "--json"],
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    return json.loads(r.stdout), out


def test_the_fit_prints_its_residuals_and_beats_a_poor_start(fitted):
    res, out = fitted
    d = res["dynamics"]
    assert res["flavour"] == "ardupilot" and d["segments"] == 1 and d["samples"] > 300
    # against the parameters it started from (the flavour's), the fit is no worse, and close: 8 cm/s RMS
    assert d["rms_velocity_xy_mps"]["fitted"] <= d["rms_velocity_xy_mps"]["defaults"] and d["rms_velocity_xy_mps"]["fitted"] < 0.1
    assert not d["vertical_fitted"]  # the square asked for no vertical motion: said, and left alone
    p = res["power"]  # ArduCopter SITL's quad: ~350 W hovering (tests/fixtures' own BATTERY_STATUS)
    assert 330 < p["hover_w"] < 380 and p["rms_w"] < 15 and p["samples"] > 200
    text = out.read_text()
    assert "velocity RMS" in text and "power RMS" in text and "not fitted" in text  # the residuals travel with the file


def test_the_fitted_file_loads_and_a_simulator_flies_the_logs_commands_like_the_log(fitted):
    res, out = fitted
    values, skipped = param_file.read(out, "ardupilot")
    assert values == pytest.approx(res["params"]) and not skipped
    log = series.load(FIXTURE)
    (seg,) = dynamics.segments(log, 3.0)

    def fly(params) -> np.ndarray:
        """The simulator, put where the log's vehicle was at the first set-point, fed the log's
        set-points at the log's times; its velocity at each of the log's samples."""
        v = Vehicle(1, params={"SIM_EKF_ORIGIN_S": 0, "SIM_PREARM_S": 0, "SIM_LOCAL_POS_S": 0, "SIM_VEL_NOISE": 0, **params})
        t0 = int(seg.samples[0, 0] * S)
        v.tick(t0)
        v.autopilot.armed, v.autopilot.landed, v.autopilot.mode = True, False, v.autopilot.flavour.by_name("GUIDED")
        _, x, y, z, vx, vy, vz = seg.samples[0]
        v.state = v.state.__class__(x, y, z, vx, vy, vz, cvx=vx, cvy=vy, cvz=vz)
        got, k = [], 0
        for t, *row in seg.samples[1:]:
            while k < len(seg.setpoints) and seg.setpoints[k, 0] <= t:
                ts, svx, svy, svz = seg.setpoints[k]
                v.receive(m.MAVLink_set_position_target_local_ned_message(0, 1, 1, m.MAV_FRAME_LOCAL_NED, TYPEMASK_VELOCITY,
                                                                          0, 0, 0, svx, svy, svz, 0, 0, 0, 0, 0), max(int(ts * S), v.now_us))
                k += 1
            v.tick(int(t * S))
            got.append((v.state.vx, v.state.vy, v.state.x, v.state.y))
        return np.array(got)

    truth = seg.samples[1:]
    err = {}
    for name, params in (("fitted", values), ("a 1 m/s/s airframe", {"WPNAV_ACCEL": 100, "PSC_JERK_XY": 2, "ATC_INPUT_TC": 0.8})):
        g = fly(params)
        err[name] = (float(np.sqrt(np.mean((g[:, :2] - truth[:, 4:6]) ** 2))),
                     float(np.abs(np.hypot(g[-1, 2] - g[0, 2], g[-1, 3] - g[0, 3]) / np.hypot(*(truth[-1, 1:3] - truth[0, 1:3])) - 1)))
    print({k: {"velocity_rms_mps": round(a, 4), "path_error": f"{100 * b:.2f} %"} for k, (a, b) in err.items()})  # (-s shows it)
    # the fitted simulator flies the square as the log did: its velocity within 0.15 m/s RMS, its path within 2 %
    assert err["fitted"][0] < 0.15 and err["fitted"][1] < 0.02, err
    assert err["a 1 m/s/s airframe"][0] > 2 * err["fitted"][0], err  # and the check can tell a wrong airframe


def test_param_files_skip_what_is_not_modelled_and_refuse_nonsense(tmp_path):
    f = tmp_path / "copter.parm"
    f.write_text("# ArduCopter's own file\nWPNAV_ACCEL 300\nFRAME_CLASS,1\nATC_INPUT_TC 0.2 # comment\n\n")
    values, skipped = param_file.read(f, "ardupilot")
    assert values == {"WPNAV_ACCEL": 300.0, "ATC_INPUT_TC": 0.2} and skipped == ["FRAME_CLASS"]
    for bad, why in (("WPNAV_ACCEL fast", "not a number"), ("WPNAV_ACCEL 9000", r"must be in \[50, 500\]"), ("JUST_A_NAME", "NAME VALUE")):
        f.write_text(bad + "\n")
        with pytest.raises(BadValue, match=why):
            param_file.read(f, "ardupilot")
    r = subprocess.run([sys.executable, "-m", "sim_vehicles", "--param-file", str(tmp_path / "none.parm")], capture_output=True, text=True,
                       timeout=60)
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1 and "cannot read it" in r.stderr


def test_a_bad_log_is_one_clear_line(tmp_path):
    junk = tmp_path / "junk.tlog"
    junk.write_bytes(b"not a log at all" * 100)
    for path in (junk, tmp_path / "missing.tlog"):
        r = subprocess.run([sys.executable, "-m", "sim_vehicles", "fit", str(path)], capture_output=True, text=True, timeout=60)
        assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1 and r.stderr.startswith("sim-vehicles fit: error:"), r.stderr


def test_the_response_model_against_its_closed_forms():
    r = response.Response(2.5, 1.0, 5.0, 5.0, 0.15)
    pos, v, cv, ca, i = (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), (0.0, 0.0)
    pos, v, cv, ca, _, i = response.advance(pos, v, cv, ca, (4.0, 0.0, 0.0), r, 6.0, i)
    # an S-curve to 4 m/s and the lag: behind a vehicle at 4 m/s from the start by lost_time_s (to 1 %)
    assert v[0] == pytest.approx(4.0, abs=1e-3) and pos[0] == pytest.approx(4.0 * (6.0 - response.lost_time_s(2.5, 5.0, 0.15, 4.0)), rel=0.01)
    pi = response.Response(20, 1, 80, 5, 1 / 2.8, drag=1.9, integral=1.0)  # PX4 SIH's dragged airframe under a PI loop
    _, v2, *_ = response.advance((0, 0, 0), (0, 0, 0), (0, 0, 0), (0, 0, 0), (2.0, 0, 0), pi, 1.0)
    _, v3, *_ = response.advance((0, 0, 0), (0, 0, 0), (0, 0, 0), (0, 0, 0), (2.0, 0, 0), pi, 30.0)
    assert 1.0 < v2[0] < 1.6 and v3[0] == pytest.approx(2.0, abs=0.01)  # 60 % fast, the rest as the integrator winds up
    no_i = response.Response(20, 1, 80, 5, 1 / 2.8, drag=1.9)
    assert response.steady((2.0, 0, 0), no_i)[0] == pytest.approx(2.0 * 2.8 / (2.8 + 1.9))  # drag without an integral: short of it
    assert response.as_params(response.for_flavour(ParamTable(None, "px4"), True), True)["SIH_KDV"] == pytest.approx(1.873)
