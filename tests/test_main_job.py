"""The README's main job end to end: launch a fleet, fly the square, print the summary."""

import re
import subprocess
import sys


def test_demo_flies_every_vehicle_and_reports():
    r = subprocess.run(
        [sys.executable, "-m", "mavtwin", "demo", "--count", "2", "--speedup", "10", "--leg-s", "3"],
        capture_output=True, text=True, timeout=120,
    )
    assert r.returncode == 0, r.stderr
    rows = [ln.split() for ln in r.stdout.splitlines() if re.match(r"\s+\d+\s+\d", ln)]
    assert [row[0] for row in rows] == ["1", "2"]
    for row in rows:
        flown, max_alt, energy_kj, battery = float(row[1]), float(row[2]), float(row[3]), int(row[4])
        # four 3 s legs of 8 m/s set-points, plus takeoff and landing; ArduCopter's guided response
        # (WPNAV_ACCEL 2.5 m/s^2, PSC_JERK_XY 5 m/s^3) needs 3.7 s to reach 8 m/s, so well short of 4 x 24 m
        assert 65 < flown < 100
        assert 4.5 < max_alt < 5.5
        assert energy_kj > 1.0 and battery < 100
        assert abs(float(row[-1].rstrip(")"))) < 0.05  # final down = 0: it landed
    assert re.search(r"fleet traffic: \d+ bytes vehicle->GCS, \d+ bytes GCS->vehicle", r.stdout)


def test_bad_cli_value_is_one_line():
    r = subprocess.run([sys.executable, "-m", "mavtwin", "demo", "--count", "0"], capture_output=True, text=True, timeout=60)
    assert r.returncode == 2
    assert len(r.stderr.strip().splitlines()) == 1 and "--count" in r.stderr


def test_scenario_command_prints_reference_figures(tmp_path):
    import json

    r = subprocess.run([sys.executable, "-m", "mavtwin", "scenario", "--json"], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    assert abs(out["start_sum_rate"] - 1669.54) < 0.01
    assert 2100 < out["static_bound_per_slot"] < 2130 and 0.92 < out["heuristic_share_of_bound"] < 0.97
    shares = {k: v["share_of_bound"] for k, v in out["baselines"].items()}
    assert list(shares) == ["heuristic", "greedy", "beam (horizon 3, beam 16)", "trajectory (best response)"]
    # as measured here: 92.87, 93.42, 93.87 and 94.51 %
    assert shares["greedy"] < shares["beam (horizon 3, beam 16)"] < shares["heuristic"] < shares["trajectory (best response)"] < 1
    assert abs(shares["trajectory (best response)"] - 0.9451) < 0.0005
    # the most any policy earns: above every baseline, below the static bound (94.59 % measured)
    assert shares["trajectory (best response)"] < out["episode_upper_bound_share"] < 1
    assert abs(out["episode_upper_bound_share"] - 0.9459) < 0.0005
    bad = tmp_path / "bad.toml"
    bad.write_text("[channel]\ntheta = -2.0\n")
    r = subprocess.run([sys.executable, "-m", "mavtwin", "scenario", "--scenario", str(bad)], capture_output=True, text=True, timeout=60)
    assert r.returncode == 1 and "channel.theta" in r.stderr and len(r.stderr.strip().splitlines()) == 1


def test_main_job_trains_evaluates_over_mavlink_and_reports(tmp_path):
    import json

    import pytest

    out = tmp_path / "main"
    r = subprocess.run([sys.executable, "-m", "mavtwin", "main", "--steps", "20000", "--out", str(out)], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    for f in ("config.json", "episodes.csv", "policy.pt", "result.json", "evaluation.json", "report.md", "convergence.png", "trajectory.png"):
        assert (out / f).exists(), f
    ev = json.loads((out / "evaluation.json").read_text())
    assert len(ev["trajectory_xy_m"]) == 51 and len(ev["trajectory_xy_m"][0]) == 4
    assert ev["trajectory_xy_m"][0] == [[0.0, 0.0]] * 4  # every UAV starts at the hangar
    report = (out / "report.md").read_text()
    assert "over MAVLink" in report and "utility U" in report and "fly-to-placement heuristic" in report
    assert "one-step greedy planner" in report and "beam (horizon 3, beam 16) planner" in report
    assert "trajectory (best response) planner" in report
    # each UAV's end against the optimum matched to the ends (least total distance), as the picture draws it
    from mavtwin.evaluation.report import gather

    stars, dist = gather(out).matched_optima()
    ends = [f"UAV {j + 1} {x:.1f} m" for j, x in enumerate(dist)]
    assert "assignment of least total distance" in report and ", ".join(ends) in report
    assert sorted(map(tuple, stars.round(6))) == sorted(map(tuple, gather(out).placement.xy.round(6)))  # each optimum once
    assert (out / "convergence.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    ea = pytest.importorskip("tensorboard.backend.event_processing.event_accumulator").EventAccumulator(str(out))
    ea.Reload()
    assert {"charts/train_return", "charts/train_basis_return", "charts/physical_R", "charts/epsilon"} <= set(ea.Tags()["scalars"])
    rows = (out / "episodes.csv").read_text().strip().splitlines()[1:]
    tb = [(e.step, e.value) for e in ea.Scalars("charts/train_basis_return")]
    assert [int(x.split(",")[0]) for x in rows] == [s for s, _ in tb]
    assert all(abs(float(x.split(",")[2]) - v) < 1e-2 * abs(v) for x, (_, v) in zip(rows, tb))
    curve = [ln.split(",") for ln in (out / "curve.csv").read_text().strip().splitlines()[1:]]
    phys = [(e.step, e.value) for e in ea.Scalars("charts/physical_R")]
    assert [int(s) for s, _ in curve] == [s for s, _ in phys] and curve[0][0] == "0"
    assert all(abs(float(v) - w) < 1e-3 * w for (_, v), (_, w) in zip(curve, phys))
