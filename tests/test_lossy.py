"""A lossy link (seeded loss, delay, jitter, reordering, duplication) in the simulator:
training over it completes, and the twin reports how stale its mirror was and what it lost."""

import json
import subprocess
import sys

import pytest

from sim_vehicles.impair import ImpairedPath, Impairment


def test_impairment_is_seeded_and_checked():
    imp = Impairment.parse("loss=0.2,duplicate=0.05,reorder=0.1,delay_ms=5,jitter_ms=5,seed=7")
    a, b = ImpairedPath(imp, "up:1"), ImpairedPath(imp, "up:1")
    plans = [a.plan(b"x") for _ in range(20_000)]
    assert plans == [b.plan(b"x") for _ in range(20_000)]  # same seed, same network
    lost = sum(not p for p in plans) / len(plans)
    assert 0.19 < lost < 0.21 and 0.04 < a.duplicated / 16_000 < 0.06
    assert all(0.005 <= d <= 0.028 for p in plans for d, _ in p)  # delay + jitter, + reorder hold, + duplicate lag
    with pytest.raises(ValueError, match="loss is a probability"):
        Impairment.parse("loss=1.5")
    with pytest.raises(ValueError, match="NAME one of"):
        Impairment.parse("drop=0.1")
    r = subprocess.run([sys.executable, "-m", "sim_vehicles", "--impair", "loss=2"], capture_output=True, text=True, timeout=30)
    assert r.returncode == 2 and "loss is a probability" in r.stderr


def test_training_at_20_percent_loss_completes_and_reports_staleness(tmp_path, fleet_factory):
    fleet = fleet_factory(2, "--lockstep", "--impair", "loss=0.2,duplicate=0.02,reorder=0.02,seed=3")
    run = tmp_path / "lossy"
    r = subprocess.run([sys.executable, "-m", "mavtwin", "train", "--physical", "2", "--steps", "12800", "--n-envs", "64",
                        "--vehicles", ",".join(fleet.urls), "--clock", fleet.clock_url, "--out", str(run)],
                       capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr[-2000:]
    res = json.loads((run / "result.json").read_text())
    st = res["training_staleness"]
    assert res["steps"] == 12800 and st["slots"] >= 200
    # 3 lost datagrams in a row (one per slot and vehicle in lockstep) look like a lost vehicle:
    # training waits, finds it again, drops that episode and goes on, and says so each time
    assert r.stderr.count("the vehicles are back") == res["rejoins"]
    assert all(s > 0 for s in st["stale_slots"]) and all(s < st["slots"] for s in st["stale_slots"])
    assert all(n > 0 for n in st["lost_frames"])  # sequence gaps: the twin saw the loss
    summary = fleet.stop()
    assert all(v["impaired_down"]["lost"] > 0 and v["impaired_up"]["lost"] > 0 for v in summary["vehicles"])
    assert summary["handler_errors"] == []
