"""`mavtwin train` survives SIGKILL and resumes exactly; `mavtwin evaluate` prices the run.

The bit-exact resume runs with --mavlink-worlds 0 (physical UAVs in-process): a fresh vehicle fleet
after a restart cannot repeat the old one's sub-metre hover errors. tests/test_train_mavlink.py
covers kill and resume with the physical UAVs on MAVLink."""

import json
import signal
import subprocess
import sys
import time

import pytest

from mavtwin.agent.threads import DEFAULT_THREADS

ARGS = ["--steps", "38400", "--n-envs", "64", "--physical", "2", "--delta", "0.8", "--checkpoint-every", "9600",
        "--select-every", "12800", "--seed", "5"]


def _train(out, *extra, wait=True):
    cmd = [sys.executable, "-m", "mavtwin", "train", *ARGS, "--mavlink-worlds", "0", "--out", str(out), *extra]
    if wait:
        return subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    return subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)


def test_sigkill_then_resume_matches_an_uninterrupted_run(tmp_path):
    whole = _train(tmp_path / "whole")
    assert whole.returncode == 0, whole.stderr
    killed = tmp_path / "killed"
    proc = _train(killed, wait=False)
    deadline = time.monotonic() + 120
    while not (killed / "checkpoint.pt").exists() and time.monotonic() < deadline:
        time.sleep(0.05)
    assert (killed / "checkpoint.pt").exists()
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    assert not (killed / "result.json").exists()  # it really died before finishing
    assert not list(killed.glob(".checkpoint-*"))  # no half-written checkpoint left behind
    resumed = _train(killed, "--resume")
    assert resumed.returncode == 0, resumed.stderr
    a = json.loads((tmp_path / "whole" / "result.json").read_text())
    b = json.loads((killed / "result.json").read_text())
    assert a["physical_return"] == b["physical_return"] and a["steps"] == b["steps"]
    assert a["selected_step"] == b["selected_step"]  # the selection state survived the kill too
    assert (tmp_path / "whole" / "episodes.csv").read_text() == (killed / "episodes.csv").read_text()
    assert a["curve"] == b["curve"] and len(a["curve"]) >= 3  # the physical-space learning curve, kill or not
    assert (tmp_path / "whole" / "curve.csv").read_text() == (killed / "curve.csv").read_text()


def test_resume_refuses_a_different_experiment(tmp_path):
    first = _train(tmp_path / "r", "--steps", "19200")  # the later --steps wins: half the run, 6 episodes
    assert first.returncode == 0, first.stderr
    # off a terminal the progress display is plain lines, a tenth of the run each, no carriage returns
    lines = [ln for ln in first.stderr.splitlines() if ln.startswith("train: ")]
    assert "\r" not in first.stderr and 5 <= len(lines) <= 12, first.stderr
    run_cfg = json.loads((tmp_path / "r" / "run_config.json").read_text())
    assert run_cfg == {"vehicles": [], "clock": None, "signing_key": None, "rejoin_s": 60.0, "swap_s": 1800.0, "sim_params": [],
                       "warm_start": None, "threads": DEFAULT_THREADS}
    r = subprocess.run([sys.executable, "-m", "mavtwin", "train", *ARGS[:-2], "--seed", "6", "--out", str(tmp_path / "r"), "--resume"],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 1 and "config field seed" in r.stderr
    r = subprocess.run([sys.executable, "-m", "mavtwin", "train", "--steps", "100", "--out", str(tmp_path / "empty"), "--resume"],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 1 and "no checkpoint" in r.stderr
    r = subprocess.run([sys.executable, "-m", "mavtwin", "train", "--delta", "-1", "--out", str(tmp_path / "bad")], capture_output=True, text=True, timeout=60)
    assert r.returncode == 1 and "--delta -1.0: must be a finite number >= 0" in r.stderr


def test_corrupt_checkpoint_is_reported(tmp_path):
    run = tmp_path / "c"
    run.mkdir()
    (run / "checkpoint.pt").write_bytes(b"\x80\x04not really a checkpoint")
    r = subprocess.run([sys.executable, "-m", "mavtwin", "train", *ARGS, "--out", str(run), "--resume"], capture_output=True, text=True, timeout=120)
    assert r.returncode == 1 and "corrupt or not a mavtwin checkpoint" in r.stderr


def test_evaluate_flies_the_policy_over_mavlink_and_prices_it(tmp_path):
    r = subprocess.run([sys.executable, "-m", "mavtwin", "train", *ARGS, "--out", str(tmp_path / "e")], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    trained = json.loads((tmp_path / "e" / "result.json").read_text())
    r = subprocess.run([sys.executable, "-m", "mavtwin", "evaluate", str(tmp_path / "e"), "--json"], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    assert out["slots"] == 50 and 1600 < out["sum_rate"] < 2113
    # measured: what the 2 physical UAVs of the one MAVLink world cost, on the wire and from batteries
    assert trained["mavlink_worlds"] == 1 and trained["training_traffic_bytes"] > 100_000
    slots = trained["steps"] // 64
    assert trained["training_measured_uav_slots"] == 2 * slots and trained["training_physical_uav_slots"] == 2 * trained["steps"]
    # priced: per physical UAV-slot, over every world's physical UAVs (64 worlds, so 64x)
    assert trained["priced_traffic_bytes"] == pytest.approx(64 * trained["training_traffic_bytes"])
    assert trained["priced_energy_j"] == pytest.approx(64 * trained["training_energy_j"])
    assert (out["traffic_bytes"], out["energy_j"]) == (trained["priced_traffic_bytes"], trained["priced_energy_j"])
    assert (out["measured_traffic_bytes"], out["measured_uav_slots"]) == (trained["training_traffic_bytes"], 2 * slots)
    assert out["evaluation_traffic_bytes"] > 10_000 and out["evaluation_energy_j"] > 1_000  # the 4-vehicle flight
    terms = out["performance"] - out["twin"] - out["physical"] - out["traffic"] - out["energy"]
    assert out["utility"] == pytest.approx(terms)
    assert out["physical"] == 2 * 50.0 and out["twin"] == pytest.approx(100 * 2.718281828 ** (-0.001 * 0.8), rel=1e-6)
    fair = out["fairness"]  # from the flown positions, in the physical space: its sum is the flight's R
    assert fair["sum_rate"] == pytest.approx(out["sum_rate"], rel=1e-6)
    assert 0 < fair["min_user_rate"] <= fair["p5_user_rate"] < fair["sum_rate"] / 100 and 0.01 < fair["jain_index"] <= 1
    assert f"Jain's index {fair['jain_index']:.3f}" in json.loads((tmp_path / "e" / "evaluation.json").read_text())["report"]
    _every_output_is_documented(tmp_path / "e")


def _every_output_is_documented(run) -> None:
    """docs/guides/output-files.md names every file this run directory holds and every field they write."""
    import csv
    import re
    from pathlib import Path

    page = (Path(__file__).resolve().parents[1] / "docs" / "guides" / "output-files.md").read_text()
    names = set(re.findall(r"`([^`]+)`", page))
    fields = {*json.loads((run / "result.json").read_text()), *json.loads((run / "run_config.json").read_text()),
              *json.loads((run / "evaluation.json").read_text())}
    for table in ("episodes.csv", "curve.csv"):
        with open(run / table) as f:
            fields |= set(next(csv.reader(f)))
    words = {w for n in names for w in re.split(r"[\s,`]+", n)}
    assert not fields - words, f"fields written but not on the page: {sorted(fields - words)}"
    files = {p.name for p in run.iterdir() if not p.name.startswith("events.out.tfevents")}
    assert not {f for f in files if not any(n == f or n.startswith(f + "/") for n in names)}, files


def test_paper_preset_is_the_plain_dqn(tmp_path):
    out = tmp_path / "p"
    r = subprocess.run([sys.executable, "-m", "mavtwin", "train", "--preset", "paper", "--steps", "6400", "--n-envs", "64", "--out", str(out)],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    cfg = json.loads((out / "config.json").read_text())
    assert (cfg["head"], cfg["double"], cfg["n_step"], cfg["gamma"], cfg["select_every"]) == ("joint", False, 1, 0.99, 0)


def test_unusable_paths_and_ports_get_one_clear_line(tmp_path):
    f = tmp_path / "a-file"
    f.write_text("")
    r = subprocess.run([sys.executable, "-m", "mavtwin", "train", "--steps", "256", "--out", str(f / "run")], capture_output=True, text=True, timeout=120)
    assert r.returncode == 1 and "cannot make the run directory" in r.stderr and "Traceback" not in r.stderr
    r = subprocess.run([sys.executable, "-m", "mavtwin", "keygen", str(f / "key")], capture_output=True, text=True, timeout=60)
    assert r.returncode == 1 and "cannot write" in r.stderr and "Traceback" not in r.stderr


def test_run_directory_edges(tmp_path):
    run = tmp_path / "short"
    # 3 batches of 64 worlds: no episode ends (50 slots), and 150 is not a whole batch
    r = subprocess.run([sys.executable, "-m", "mavtwin", "train", "--steps", "150", "--n-envs", "64", "--mavlink-worlds", "0",
                        "--learning-starts", "256", "--out", str(run)], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    assert "150 rounded up to 192" in r.stderr
    assert (run / "episodes.csv").read_text().strip() == "step,train_return,train_basis_return,epsilon,traffic_bytes,energy_j,twin_residual_var,twin_residual_mean,twin_theta,twin_g0_db"
    assert json.loads((run / "result.json").read_text())["steps"] == 192
    curve = (run / "curve.csv").read_text().strip().splitlines()  # the untrained network, then the last one
    assert curve[0] == "step,physical_R" and [ln.split(",")[0] for ln in curve[1:]] == ["0", "192"]
    rep = subprocess.run([sys.executable, "-m", "mavtwin", "report", str(run)], capture_output=True, text=True, timeout=120)
    assert rep.returncode == 0, rep.stderr
    assert (run / "report.md").exists() and (run / "convergence.png").exists()
    # a second run into the same folder is refused, before anything is written
    again = subprocess.run([sys.executable, "-m", "mavtwin", "train", "--steps", "150", "--out", str(run)], capture_output=True, text=True, timeout=120)
    assert again.returncode == 1 and "already holds a run" in again.stderr and "--resume" in again.stderr
    # a bad argument leaves no run directory behind
    bad = tmp_path / "bad"
    r = subprocess.run([sys.executable, "-m", "mavtwin", "train", "--physical", "1", "--vehicles", "udpout:127.0.0.1:9",
                        "--clock", "garbage", "--out", str(bad)], capture_output=True, text=True, timeout=60)
    assert r.returncode == 1 and "bad --clock URL 'garbage'" in r.stderr and not bad.exists()


def test_resume_says_where_it_resumed(tmp_path):
    run = tmp_path / "r"
    args = ["--steps", "6400", "--n-envs", "64", "--mavlink-worlds", "0", "--checkpoint-every", "3200", "--select-every", "0"]
    assert subprocess.run([sys.executable, "-m", "mavtwin", "train", *args, "--out", str(run)], capture_output=True, timeout=120).returncode == 0
    r = subprocess.run([sys.executable, "-m", "mavtwin", "train", *args[:1], "9600", *args[2:], "--out", str(run), "--resume"],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    assert f"resumed {run} at step 6400" in r.stderr
