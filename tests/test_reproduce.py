"""`mavtwin reproduce --quick` end to end, `mavtwin plan` on its fit, and a sweep that gives
the same numbers in the process pool as in this process."""

import json
import subprocess
import sys

import pytest

from mavtwin.experiments.sweep import RunSpec, run_all, run_one

FIGS = ("fig2_virtual_uavs", "fig3_noise", "fig4_utility", "fig5_alpha", "fig6_beta")


@pytest.mark.slow
def test_reproduce_quick_writes_every_figure_and_the_summary(tmp_path):
    out = tmp_path / "rep"
    r = subprocess.run([sys.executable, "-m", "mavtwin", "reproduce", "--quick", "--out", str(out)],
                       capture_output=True, text=True, timeout=900)
    assert r.returncode == 0, r.stderr[-3000:]
    for name in FIGS:
        assert (out / f"{name}.png").stat().st_size > 10_000
        assert len((out / f"{name}.csv").read_text().splitlines()) > 5
    summary = (out / "summary.md").read_text()
    for claim in ("More virtual UAVs", "More noise", "The twin beats all-physical", "G's choice is best across alpha",
                  "G's choice is best across beta", "biased upward", "The default trade-off"):
        assert claim in summary
    assert summary.count("agrees") + summary.count("disagrees") >= 5  # a verdict per claim
    m = json.loads((out / "measurements.json").read_text())
    assert len(m["runs"]) == 18 * 2 and {r["seed"] for r in m["runs"]} == {0, 1}
    assert all(r["steps"] == m["plan"]["steps"] for r in m["runs"])
    assert m["measured_costs"]["kbyte_per_uav"] > 10 and m["measured_costs"]["kjoule_per_uav"] > 10
    p = subprocess.run([sys.executable, "-m", "mavtwin", "plan", "--fit", str(out), "--alpha", "200", "--json"],
                       capture_output=True, text=True, timeout=120)
    assert p.returncode == 0, p.stderr
    plan = json.loads(p.stdout)
    assert plan["weights"]["alpha"] == 200 and 0 <= plan["g"]["k"] <= 4 and plan["g"]["delta"] > 0
    assert plan["oracle"]["utility"] >= plan["g"]["utility"] - 1e-9  # the grid search is the check
    r = subprocess.run([sys.executable, "-m", "mavtwin", "plan", "--fit", str(tmp_path / "nothing")], capture_output=True, text=True)
    assert r.returncode == 1 and "run 'mavtwin reproduce' first" in r.stderr


def test_a_sweep_gives_the_same_numbers_in_the_pool_as_here():
    specs = [RunSpec(2, 0.8, 0, 6400), RunSpec(0, 3.2, 1, 6400)]
    here = [run_one(s) for s in specs]
    pooled = run_all(specs, workers=2)
    assert [(h["physical_return"], h["curve"]) for h in here] == [(p["physical_return"], p["curve"]) for p in pooled]
