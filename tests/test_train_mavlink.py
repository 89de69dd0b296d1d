"""Training with the physical UAVs on MAVLink: a lost vehicle stops it with a usable
checkpoint, a killed trainer takes its launched fleet with it, and both runs resume."""

import json
import os
import signal
import subprocess
import sys
import time

import pytest

from mavtwin.agent import checkpoint

ARGS = ["--steps", "25600", "--n-envs", "64", "--physical", "2", "--delta", "0.8", "--checkpoint-every", "6400", "--seed", "3"]


def _train(out, *extra):
    return [sys.executable, "-m", "mavtwin", "train", *ARGS, "--out", str(out), *extra]


def _rows(run) -> int:
    f = run / "episodes.csv"
    return len(f.read_text().splitlines()) - 1 if f.exists() else 0


def _wait(cond, timeout_s: float) -> bool:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if cond():
            return True
        time.sleep(0.05)
    return False


def test_lost_vehicle_stops_training_with_a_checkpoint_then_resume_finishes(tmp_path, fleet_factory):
    run = tmp_path / "lost"
    fleet = fleet_factory(2, "--lockstep")
    urls = ",".join(fleet.urls)
    proc = subprocess.Popen(_train(run, "--vehicles", urls, "--clock", fleet.clock_url, "--rejoin-s", "2"), stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    assert _wait(lambda: _rows(run) >= 3, 120), "training never got going"
    fleet.proc.send_signal(signal.SIGKILL)  # the physical vehicles vanish mid-episode
    t0 = time.monotonic()
    _, err = proc.communicate(timeout=60)
    assert time.monotonic() - t0 < 15  # flagged lost within the slot timeout, waited 2 s for it, no hang
    assert proc.returncode == 1
    assert "training stopped at step" in err and "lost" in err and "--resume" in err, err
    st = checkpoint.load(run)
    assert st["aborted"] and st["steps"] > 0 and st["measured"]["traffic_bytes"] > 0
    assert not (run / "result.json").exists()

    fresh = fleet_factory(2, "--lockstep")
    r = subprocess.run(_train(run, "--resume", "--vehicles", ",".join(fresh.urls), "--clock", fresh.clock_url),
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    res = json.loads((run / "result.json").read_text())
    assert res["steps"] == 25600 and res["mavlink_worlds"] == 1
    assert res["training_traffic_bytes"] > st["measured"]["traffic_bytes"]  # both sessions' traffic counted
    steps = [int(line.split(",")[0]) for line in (run / "episodes.csv").read_text().splitlines()[1:]]
    # strictly increasing across the stop; the aborted episode's partial steps still count
    assert steps == sorted(set(steps)) and 25600 - 3200 < steps[-1] <= 25600


def _children(pid: int) -> list[int]:
    kids = []
    for task in os.listdir(f"/proc/{pid}/task"):
        with open(f"/proc/{pid}/task/{task}/children") as f:
            kids += [int(x) for x in f.read().split()]
    return kids


def _alive(pid: int) -> bool:
    try:
        with open(f"/proc/{pid}/stat") as f:
            return f.read().split()[2] != "Z"
    except FileNotFoundError:
        return False


def test_sigkilled_trainer_takes_its_fleet_along_and_resumes(tmp_path):
    run = tmp_path / "killed"
    proc = subprocess.Popen(_train(run), stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    assert _wait(lambda: (run / "checkpoint.pt").exists(), 120)
    fleets = _children(proc.pid)
    assert len(fleets) == 1  # the sim_vehicles fleet it launched for its 2 physical UAVs
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    assert _wait(lambda: not _alive(fleets[0]), 10), "the launched fleet outlived its trainer"
    saved = checkpoint.load(run)["steps"]
    r = subprocess.run(_train(run, "--resume"), capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    assert f"{saved}" in (run / "episodes.csv").read_text()
    assert json.loads((run / "result.json").read_text())["steps"] == 25600


def test_a_restarted_fleet_rejoins_and_training_goes_on(tmp_path, fleet_factory):
    run = tmp_path / "rejoin"
    fleet = fleet_factory(2, "--lockstep")
    proc = subprocess.Popen(_train(run, "--vehicles", ",".join(fleet.urls), "--clock", fleet.clock_url), stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    assert _wait(lambda: _rows(run) >= 2, 120), "training never got going"
    fleet.proc.send_signal(signal.SIGKILL)  # mid-episode
    fleet.proc.wait()
    time.sleep(1.0)
    fleet_factory(2, "--lockstep", base_port=fleet.base_port)  # the same vehicles, rebooted
    _, err = proc.communicate(timeout=240)
    assert proc.returncode == 0, err[-2000:]
    assert "waiting up to" in err and "the vehicles are back" in err
    res = json.loads((run / "result.json").read_text())
    assert res["rejoins"] >= 1 and res["steps"] == 25600


@pytest.mark.slow  # 260 vehicles' bring-up: about 15-30 s
def test_every_world_on_mavlink_spans_two_fleets_and_measures_every_uav(tmp_path):
    """--mavlink-worlds all: 130 worlds x K = 2 = 260 vehicles, past one fleet's 250 system ids."""
    run = tmp_path / "all"
    r = subprocess.run([sys.executable, "-m", "mavtwin", "train", "--steps", "6500", "--n-envs", "130", "--physical", "2",
                        "--mavlink-worlds", "all", "--select-every", "0", "--learning-starts", "2000", "--out", str(run)],
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    res = json.loads((run / "result.json").read_text())
    assert res["mavlink_worlds"] == 130 and json.loads((run / "config.json").read_text())["mavlink_worlds"] == 130
    # every physical UAV-slot of the data was flown: the costs are measured, not extrapolated
    assert res["training_measured_uav_slots"] == res["training_physical_uav_slots"] == 2 * 6500
    assert res["priced_traffic_bytes"] == res["training_traffic_bytes"] > 260 * 1000
    assert res["priced_energy_j"] == res["training_energy_j"] > 0
    st = res["training_staleness"]
    assert len(st["lost_frames"]) == 260 and sum(st["lost_frames"]) == 0 and sum(st["stale_slots"]) == 0
    assert len(list((run / "tlog" / "train").glob("*.tlog"))) == 260


def test_a_pilot_who_takes_two_vehicles_keeps_them_until_the_operator_hands_them_back(tmp_path, fleet_factory):
    """Another station flips both vehicles' flight-mode switch to LOITER mid-training: the run
    says who holds them, sends them nothing that steers, and waits; ``mavtwin hand-back`` gives
    them back, and the run finishes."""
    import threading

    from conftest import connect, wait_msg

    run = tmp_path / "taken"
    fleet = fleet_factory(2, "--lockstep", "--param", "FLTMODE3=5")
    proc = subprocess.Popen(_train(run, "--vehicles", ",".join(fleet.urls), "--clock", fleet.clock_url, "--rejoin-s", "120"),
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    said: list[str] = []
    reader = threading.Thread(target=lambda: said.extend(proc.stderr), daemon=True)
    reader.start()
    assert _wait(lambda: _rows(run) >= 2, 120), "training never got going"
    pilots = [connect(url, source_system=77) for url in fleet.urls]
    sysids = [wait_msg(p, "HEARTBEAT", 5, lambda h: h.get_srcComponent() == 1).get_srcSystem() for p in pilots]
    try:
        for _ in range(10):  # the pilot's switch to position 3, refreshed as a transmitter does
            for p, sysid in zip(pilots, sysids):
                p.mav.rc_channels_override_send(sysid, 1, 65535, 65535, 65535, 65535, 1400, 65535, 65535, 65535)
            time.sleep(0.1)
        def named() -> set[str]:  # the vehicles the run said were taken
            return {u for u in fleet.urls for s in said if "taken out of GUIDED" in s and "now in LOITER" in s and u in s}

        assert _wait(lambda: named() == set(fleet.urls), 30), "".join(said)[-2000:]  # both, each named
        rows = _rows(run)
        t_end, modes = time.monotonic() + 3.0, {i: [] for i in range(len(pilots))}
        while time.monotonic() < t_end:  # every heartbeat since the pilot's switch, in the order sent
            for i, p in enumerate(pilots):
                hb = p.recv_match(type="HEARTBEAT", blocking=True, timeout=0.1)
                if hb is not None and hb.get_srcComponent() == 1:
                    modes[i].append(hb.custom_mode)
        for seq in modes.values():  # GUIDED until the switch; from the first LOITER on, LOITER only: never switched back
            assert 5 in seq and set(seq[seq.index(5):]) == {5}, seq
        assert _rows(run) == rows  # and the run waits
    finally:
        for p in pilots:
            p.close()
    back = subprocess.run([sys.executable, "-m", "mavtwin", "hand-back", str(run)], capture_output=True, text=True, timeout=60)
    assert back.returncode == 0 and "handed back" in back.stdout, back.stderr
    try:
        proc.wait(timeout=240)
    except subprocess.TimeoutExpired:
        proc.kill()
        reader.join(timeout=10)
        raise AssertionError("the run never finished after the hand-back: " + "".join(said)[-3000:]) from None
    reader.join(timeout=10)
    assert proc.returncode == 0, "".join(said)[-2000:]
    assert any("the vehicles are back" in s for s in said)
    res = json.loads((run / "result.json").read_text())
    assert res["rejoins"] >= 1 and res["steps"] == 25600 and not (run / "hand-back").exists()
