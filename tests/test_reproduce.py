"""`mavtwin reproduce`: the quick smoke test end to end (and going on where it stopped),
`mavtwin plan` on its fit, the full run behind `slow`, and a sweep that gives the same
numbers in the process pool as in this process."""

import json
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

from mavtwin.experiments.figures import NAMES
from mavtwin.experiments.sweep import RunSpec, run_all, run_one

CLAIMS = ("More virtual UAVs → worse convergence, at the paper's δ", "More virtual UAVs → worse convergence, past the 1 % tolerance",
          "More noise → worse convergence (per_pair noise, over the paper's range)", "More noise → worse convergence (reward noise",
          "The twin beats all-physical on utility", "G's choice is best across alpha", "G's choice is best across beta")


def _reproduce(out: Path, *args: str, timeout: int) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "mavtwin", "reproduce", "--out", str(out), *args],
                          capture_output=True, text=True, timeout=timeout)


def _check_outputs(out: Path, seeds: int) -> tuple[str, dict]:
    for name in NAMES:
        assert (out / f"{name}.png").stat().st_size > 10_000
        csv = (out / f"{name}.csv").read_text().splitlines()
        assert len(csv) > 5
        if name != "fig7_break_even":  # G's K against the price, drawn from the means
            assert "seed" in csv[0]  # per-seed values, not only means
    summary = (out / "summary.md").read_text()
    for claim in CLAIMS:
        assert claim in summary
    for section in ("## Past the heuristic", "The twin's tolerance", "biases the twin's reward upward", "Training cost, measured and priced",
                    "## G, checked against what was measured", "## The price at which a physical UAV pays", "The default trade-off",
                    "Cannot be told apart", "Made by commit"):
        assert section in summary
    rows = [ln for ln in summary.splitlines() if ln.startswith("| Fig ")]
    assert len(rows) == 8 and all(re.search(r"\| \[-?[\d.]+, -?[\d.]+\] \| \*\*(agrees|disagrees|not resolved)\*\* \|", r) for r in rows)
    m = json.loads((out / "measurements.json").read_text())
    assert all(r["steps"] == m["plan"]["steps"] for r in m["runs"])
    per_point = {}
    for r in m["runs"]:
        per_point.setdefault((r["physical"], r["delta"], r["noise_model"]), set()).add(r["seed"])
    assert all(s == set(range(seeds)) for s in per_point.values())  # every point under every seed: the pairing
    assert m["measured_costs"]["kbyte_per_uav_slot"] > 0.05 and m["measured_costs"]["kjoule_per_uav_slot"] > 0.1
    _check_facts(json.loads((out / "summary.json").read_text()), summary, rows, seeds)
    return summary, m


def _check_facts(f: dict, summary: str, rows: list[str], seeds: int) -> None:
    """summary.json states what summary.md does: the same commit, margins, verdicts and G check."""
    assert f"Made by commit `{f['commit']}` on {f['cpu']}." in summary
    ph = f["past_heuristic"]
    assert len(ph["per_seed"]) == seeds and ", ".join(f"{x:+.1f}" for x in ph["per_seed"]) in summary
    assert len(f["claims"]) == len(rows)
    for c, row in zip(f["claims"], rows):
        assert c["statement"] in row and f"**{c['verdict']}**" in row and f"{c['mean']:+.2f}" in row
    g = f["g_check"]
    assert f"measurably worse than a measured point of its space at {len(g['worse_at'])} of {g['weights']} weights" in summary
    assert f"At the measured price G's K is {f['price']['g_k_at_measured_price']}." in summary


@pytest.mark.slow
def test_reproduce_quick_writes_every_figure_the_summary_and_goes_on_where_it_stopped(tmp_path):
    out = tmp_path / "rep"
    r = _reproduce(out, "--quick", timeout=900)
    assert r.returncode == 0, r.stderr[-3000:]
    summary, m = _check_outputs(out, 2)
    assert "A smoke test" in summary and "**agrees**" not in summary and "**disagrees**" not in summary
    assert len(m["runs"]) >= 16 * 2
    # stopped after its runs: started again, it trains nothing it already has
    lines = (out / "runs.jsonl").read_text().splitlines()
    (out / "runs.jsonl").write_text("\n".join(lines[:-1]) + "\n" + lines[-1][: len(lines[-1]) // 2])  # a torn last line
    again = _reproduce(out, "--quick", timeout=900)
    assert again.returncode == 0, again.stderr[-3000:]
    assert f"{len(lines) - 1} runs already in" in again.stderr and "1 runs to train" in again.stderr
    def numbers(runs):  # all but the wall time a run took
        return [{k: v for k, v in r.items() if k != "seconds"} for r in runs]

    assert numbers(json.loads((out / "measurements.json").read_text())["runs"]) == numbers(m["runs"])  # retrained or kept
    p = subprocess.run([sys.executable, "-m", "mavtwin", "plan", "--fit", str(out), "--alpha", "200", "--json"],
                       capture_output=True, text=True, timeout=120)
    assert p.returncode == 0, p.stderr
    plan = json.loads(p.stdout)
    assert plan["weights"]["alpha"] == 200 and 0 <= plan["g"]["k"] <= 4 and plan["g"]["delta"] > 0
    assert plan["oracle"]["utility"] >= plan["g"]["utility"] - 1e-9  # the grid search is the check
    lo, hi = plan["g"]["performance_interval"]
    assert lo <= plan["g"]["performance"] <= hi
    assert any(t["k"] == plan["oracle"]["k"] and t["delta_min"] <= plan["oracle"]["delta"] <= t["delta_max"]
               for t in plan["cannot_be_told_apart"])  # the best cannot be told apart from itself
    r = subprocess.run([sys.executable, "-m", "mavtwin", "plan", "--fit", str(tmp_path / "nothing")], capture_output=True, text=True)
    assert r.returncode == 1 and "run 'mavtwin reproduce' first" in r.stderr


@pytest.mark.slow
@pytest.mark.timeout(6000)
def test_the_full_reproduce_decides_with_ten_seeds(tmp_path):
    """The full run (under two hours on 2 cores). MAVTWIN_REPRODUCE_OUT keeps its output."""
    out = Path(os.environ.get("MAVTWIN_REPRODUCE_OUT") or tmp_path / "full")
    r = _reproduce(out, timeout=7200)
    assert r.returncode == 0, r.stderr[-3000:]
    summary, m = _check_outputs(out, 10)
    assert "A smoke test" not in summary and m["plan"]["steps"] >= 300_000 and m["plan"]["preset"] == "best-m4"
    assert "All-physical beats the fly-to-placement heuristic" in summary and "on every seed" in summary


def test_a_sweep_gives_the_same_numbers_in_the_pool_as_here():
    specs = [RunSpec(2, 0.8, 0, 6400), RunSpec(0, 3.2, 1, 6400)]
    here = [run_one(s) for s in specs]
    pooled = run_all(specs, workers=2)
    assert [(h["physical_return"], h["curve"]) for h in here] == [(p["physical_return"], p["curve"]) for p in pooled]


def test_reproduce_refuses_a_single_seed(tmp_path):
    r = _reproduce(tmp_path / "x", "--quick", "--seeds", "1", timeout=60)
    assert r.returncode != 0 and "at least 2 seeds" in r.stderr
