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
        assert 80 < flown < 120  # four 24 m legs (3 s at 8 m/s), plus takeoff and landing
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
    bad = tmp_path / "bad.toml"
    bad.write_text("[channel]\ntheta = -2.0\n")
    r = subprocess.run([sys.executable, "-m", "mavtwin", "scenario", "--scenario", str(bad)], capture_output=True, text=True, timeout=60)
    assert r.returncode == 1 and "channel.theta" in r.stderr and len(r.stderr.strip().splitlines()) == 1
