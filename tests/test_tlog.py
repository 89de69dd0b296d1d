"""Telemetry logs: the twin and the fleet record .tlog, replay rebuilds the flight exactly,
independent parsers agree, a served log is seen live, and damaged logs lose only what is
damaged."""

import collections
import json
import os
import socket
import subprocess
import sys
import threading
from pathlib import Path

import numpy as np
import pytest
from conftest import HOST, free_port

from mavtwin.model.scenario import load
from mavtwin.tlog.flight import legs, rebuild
from mavtwin.tlog.replay import load_logs, summarise
from mavtwin.tlog.serve import serve
from mavtwin.twin.physical import PhysicalUAVs
from sim_vehicles.wire.tlog_read import TlogError, parse, read

os.environ.setdefault("MAVLINK20", "1")
from pymavlink import mavutil  # noqa: E402

FIXTURE = Path(__file__).resolve().parents[1] / "tests" / "fixtures" / "arducopter-sitl-guided-square.tlog"  # from shared/fixtures
SC = load("paper")


@pytest.fixture(scope="module")
def recorded(tmp_path_factory):
    """Two lockstep vehicles flown 30 slots by the twin, both sides logging."""
    from mavtwin.twin.launch import FleetProcess

    d = tmp_path_factory.mktemp("rec")
    proc = FleetProcess(2, "--lockstep", "--log", str(d / "sim"))
    fl = PhysicalUAVs(SC, 1, 2, proc.urls, proc.clock_url, log_dir=d / "twin")
    samples = [[], []]
    try:
        fl.home()
        for k in range(30):
            fl.fly(fl.xy() + np.array([[8.0, 0.0], [0.0, 8.0]]) * (1 if k < 15 else -1))
            for j, mir in enumerate(fl.fleet.mirrors):
                samples[j].append((mir.position_ms, *mir.ned))
        traffic = [s.traffic for s in fl.fleet.sessions]
    finally:
        fl.close(land=False)
        proc.stop()
    return d, traffic, samples


def test_record_then_replay_reproduces_trajectory_and_traffic_exactly(recorded):
    d, traffic, samples = recorded
    s, flight, _ = summarise(load_logs(sorted((d / "twin").glob("*.tlog"))), SC)
    assert s["skipped"] == [] and [v["sysid"] for v in s["vehicles"]] == [1, 2]
    for v, tr, mine in zip(flight.vehicles.values(), traffic, samples):
        assert v.from_vehicle.by_type == tr.by_type_in and v.to_vehicle.by_type == tr.by_type_out
        assert v.from_vehicle.bytes_by_type == tr.bytes_by_type_in and v.to_vehicle.bytes_by_type == tr.bytes_by_type_out
        assert (v.from_vehicle.msgs, v.from_vehicle.bytes, v.to_vehicle.msgs, v.to_vehicle.bytes) == (
            tr.msgs_in, tr.bytes_in, tr.msgs_out, tr.bytes_out)
        logged = {(b, n, e, dd) for _, b, n, e, dd in v.pos}
        assert set(mine) <= logged  # every position the mirror held is in the log, bit for bit
    # the vehicle side's own log saw the same conversation from the other end
    sim, _, _ = summarise(load_logs(sorted((d / "sim").glob("*.tlog"))), SC)
    for a, b in zip(sim["vehicles"], s["vehicles"]):
        assert a["from_vehicle"]["by_type"] == b["from_vehicle"]["by_type"]
        assert a["to_vehicle"]["by_type"] == b["to_vehicle"]["by_type"]


def test_independent_parsers_count_what_the_twin_counted(recorded):
    d, traffic, _ = recorded
    log = d / "twin" / "vehicle-01.tlog"
    want = traffic[0].by_type_in + traffic[0].by_type_out
    dump = subprocess.run([str(Path(sys.executable).parent / "mavlogdump.py"), "--format", "json", str(log)],
                          capture_output=True, text=True, timeout=120)
    assert dump.returncode == 0, dump.stderr
    assert collections.Counter(json.loads(line)["meta"]["type"] for line in dump.stdout.splitlines()) == want
    fast = pytest.importorskip("fasttlogparser")
    msgs, ids = fast.parseTLog(str(log))
    assert {k: len(next(iter(v.values()))) for k, v in msgs.items()} == dict(want)
    assert set(ids) == {1, 255}


def test_the_real_arducopter_log_replays_its_square():
    s, flight, g = summarise(read(FIXTURE), SC)
    assert s["frames"] == 17571 and len(s["types"]) == 39 and s["skipped"] == []
    assert {k: s["types"][k] for k in ("PARAM_VALUE", "GLOBAL_POSITION_INT", "LOCAL_POSITION_NED", "HEARTBEAT",
                                        "SET_POSITION_TARGET_LOCAL_NED", "COMMAND_LONG", "COMMAND_ACK", "STATUSTEXT")} == {
        "PARAM_VALUE": 1383, "GLOBAL_POSITION_INT": 935, "LOCAL_POSITION_NED": 620, "HEARTBEAT": 179,
        "SET_POSITION_TARGET_LOCAL_NED": 117, "COMMAND_LONG": 11, "COMMAND_ACK": 11, "STATUSTEXT": 30}
    (v,) = s["vehicles"]
    assert v["sysid"] == 1 and v["from_vehicle"]["msgs"] + v["to_vehicle"]["msgs"] == 17571
    assert v["to_vehicle"]["by_type"]["SET_POSITION_TARGET_LOCAL_NED"] == 117
    sq = legs(flight.vehicles[1])
    assert [round(x["heading_deg"]) for x in sq] == [0, 90, 180, 270]
    assert all(95 < x["length_m"] < 115 and 4.5 < x["alt_m"] < 5.5 and 13 < x["duration_s"] < 17 for x in sq)
    assert g is not None and 1600 < s["sum_rate_mean"] < 2112


def test_a_served_log_is_seen_live_by_pymavlink():
    port = free_port()
    gcs = mavutil.mavlink_connection(f"udpin:{HOST}:{port}", dialect="ardupilotmega")
    # the log opens with 1,383 PARAM_VALUE frames in a burst: on a loaded host Python's parser
    # falls behind it, and the default 208 KB socket buffer (~300 datagrams) overflows; loopback
    # itself loses nothing, which is what this test checks
    gcs.port.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 4 << 20)
    log = read(FIXTURE)
    flight = rebuild(log)
    sent = []
    t = threading.Thread(target=lambda: sent.append(serve(log, flight, f"udpout:{HOST}:{port}", speedup=5.0)))
    t.start()
    got = collections.Counter()
    try:
        while t.is_alive() or got.total() < 17410:
            msg = gcs.recv_match(blocking=True, timeout=1.0)
            if msg is None:
                break
            got[msg.get_type()] += 1
    finally:
        t.join()
        gcs.close()
    assert sent == [17410]  # the vehicle side only
    assert got == flight.vehicles[1].from_vehicle.by_type  # every vehicle frame, by type: loopback loses none


def test_damaged_logs_lose_only_the_damage():
    data = FIXTURE.read_bytes()
    whole = parse(data)
    offs = [f.offset for f in whole.frames]
    # truncated mid-frame
    cut = offs[1000] + 20
    t = parse(data[:cut])
    assert len(t.frames) == 1000 and t.skipped[-1].offset == offs[1000] and t.skipped[-1].reason == "truncated frame"
    # garbage between records: every frame survives, each insertion is reported where it is
    g = bytearray()
    junk = bytes(range(256)) * 2
    marks = []
    for i, f in enumerate(whole.frames):
        if i in (10, 500, 9000):
            marks.append(len(g))
            g += junk
        g += data[f.offset : f.offset + 8 + len(f.raw)]
    gl = parse(bytes(g))
    assert len(gl.frames) == len(whole.frames)
    assert [s.offset for s in gl.skipped] == marks and all(s.length == len(junk) for s in gl.skipped)
    # bit flips inside frames: those frames, and only those, are lost
    c = bytearray(data)
    hit = [100, 2000, 15000]
    for i in hit:
        c[offs[i] + 8 + 6] ^= 0xFF
    cl = parse(bytes(c))
    assert len(cl.frames) == len(whole.frames) - len(hit)
    assert [s.offset for s in cl.skipped] == [offs[i] for i in hit]


def test_not_a_tlog_and_empty_logs(tmp_path):
    bad = tmp_path / "notes.tlog"
    bad.write_text("this is not a telemetry log\n" * 100)
    with pytest.raises(TlogError, match="not a telemetry log"):
        read(bad)
    r = subprocess.run([sys.executable, "-m", "mavtwin", "replay", str(bad)], capture_output=True, text=True, timeout=60)
    assert r.returncode == 1 and "not a telemetry log" in r.stderr
    empty = tmp_path / "empty.tlog"
    empty.write_bytes(b"")
    r = subprocess.run([sys.executable, "-m", "mavtwin", "replay", str(empty), "--json"], capture_output=True, text=True, timeout=60)
    out = json.loads(r.stdout)  # what there is, said; then the error: nothing to price
    assert out["frames"] == 0 and out["vehicles"] == [] and out["slots"] == 0
    assert r.returncode == 1 and "no whole slot" in r.stderr and len(r.stderr.strip().splitlines()) == 1, r.stderr


def test_a_logged_flight_warm_starts_training(tmp_path):
    def mavtwin(*a, timeout=300):
        return subprocess.run([sys.executable, "-m", "mavtwin", *a], capture_output=True, text=True, timeout=timeout)

    run = tmp_path / "r"
    short = ["--steps", "6400", "--n-envs", "64", "--physical", "2", "--mavlink-worlds", "0", "--select-every", "0"]
    assert (r := mavtwin("train", *short, "--out", str(run))).returncode == 0, r.stderr
    assert (r := mavtwin("evaluate", str(run))).returncode == 0, r.stderr  # records RUN/tlog/evaluate-001
    assert f"its logs: {run / 'tlog' / 'evaluate-001'}" in r.stdout
    logs = sorted((run / "tlog" / "evaluate-001").glob("*.tlog"))
    assert len(logs) == 4
    sizes = [p.stat().st_size for p in logs]
    assert (r := mavtwin("evaluate", str(run))).returncode == 0, r.stderr  # a re-evaluation: its own logs, the first untouched
    assert [p.stat().st_size for p in logs] == sizes and len(list((run / "tlog" / "evaluate-002").glob("*.tlog"))) == 4
    assert json.loads((run / "evaluation.json").read_text())["tlog_dir"] == str(run / "tlog" / "evaluate-002")
    tr_file = tmp_path / "flight.npz"
    r = mavtwin("replay", str(run / "tlog" / "evaluate-001"), "--json", "--to-transitions", str(tr_file), "--out", str(tmp_path / "rp"))
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    assert [v["sysid"] for v in out["vehicles"]] == [1, 2, 3, 4] and out["slots"] >= 45  # the 50 flown, less the partial edges
    n = out["transitions"]["count"]
    assert 25 <= n <= out["slots"]  # hovering, clipped or accelerating slots are left out
    z = np.load(tr_file)
    assert z["obs"].shape == (n, 8) and ((z["heads"] >= 0) & (z["heads"] < 4)).all()
    assert set(z["reward"].round(3)) <= set(np.float32(x).round(3) for x in
                                            np.loadtxt(tmp_path / "rp" / "slots.csv", delimiter=",", skiprows=1)[:, 2])
    assert {p.name for p in (tmp_path / "rp").iterdir()} >= {"trajectory.csv", "traffic.csv", "slots.csv", "trajectories.png", "sum_rate.png"}
    warm = tmp_path / "w"
    assert (r := mavtwin("train", *short, "--warm-start", str(tr_file), "--out", str(warm))).returncode == 0, r.stderr
    assert json.loads((warm / "result.json").read_text())["warm_start_transitions"] == n
    junk = tmp_path / "junk.npz"
    junk.write_text("not numpy")
    r = mavtwin("train", *short, "--warm-start", str(junk), "--out", str(tmp_path / "j"))
    assert r.returncode == 1 and "not a mavtwin transitions file" in r.stderr


def test_replay_prices_a_runs_training_logs_as_evaluate_does(tmp_path):
    """One price per run: the training logs' bytes, replayed, are priced over the run's
    physical UAV-slots by the rule evaluate uses, to the same traffic and energy terms."""
    def mavtwin(*a):
        return subprocess.run([sys.executable, "-m", "mavtwin", *a], capture_output=True, text=True, timeout=300)

    run = tmp_path / "r"
    assert (r := mavtwin("train", "--steps", "6400", "--n-envs", "64", "--physical", "1", "--mavlink-worlds", "1",
                         "--select-every", "0", "--out", str(run))).returncode == 0, r.stderr
    assert (r := mavtwin("evaluate", str(run), "--json")).returncode == 0, r.stderr
    ev = json.loads(r.stdout)
    r = mavtwin("replay", str(run / "tlog" / "train"), "--json")
    assert r.returncode == 0, r.stderr
    rp = json.loads(r.stdout)
    assert rp["costs"]["traffic_bytes"] == ev["traffic_bytes"] and rp["costs"]["measured_uav_slots"] == ev["measured_uav_slots"]
    assert abs(rp["costs"]["traffic"] - ev["traffic"]) < 1e-9 and abs(rp["costs"]["energy"] - ev["energy"]) < 1e-9
    assert f"the run's U, with R = {ev['sum_rate']:.1f}" in rp["pricing"]
    r = mavtwin("replay", str(run / "tlog" / "evaluate-001"), "--json")  # not training: priced as measured, and said so
    assert r.returncode == 0 and json.loads(r.stdout)["pricing"].startswith("assumed: the logged flight is all the physical flying")


def test_open_logs_reach_the_disk_unclosed_and_share_one_flush_thread(tmp_path):
    """What a crash keeps: a record is in the file within about a second with the log still
    open; 64 open logs (every world's vehicles) are flushed by one thread, not 64."""
    import time

    from sim_vehicles.wire.tlog_write import FLUSH_EVERY_S, TlogWriter, record

    frame = bytes(mavutil.mavlink.MAVLink_heartbeat_message(6, 8, 0, 0, 0, 3).pack(mavutil.mavlink.MAVLink(None, 255, 190)))
    writers = [TlogWriter(tmp_path / f"v{i}.tlog") for i in range(64)]
    try:
        for i, w in enumerate(writers):
            w.write(1_000_000 + i, frame)
        assert sum(t.name.startswith("tlog") for t in threading.enumerate()) == 1
        deadline = time.monotonic() + 4 * FLUSH_EVERY_S + 1.0
        while time.monotonic() < deadline and any((tmp_path / f"v{i}.tlog").stat().st_size == 0 for i in range(64)):
            time.sleep(0.05)
        for i in range(64):
            assert (tmp_path / f"v{i}.tlog").read_bytes() == record(1_000_000 + i, frame)
    finally:
        for w in writers:
            w.close()
