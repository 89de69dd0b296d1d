"""MAVLink 2 signing end to end: the simulator obeys only frames signed with its key (and
signs its telemetry); the twin signs and checks the same way; pymavlink's own signing
implementation interoperates; key files are private and never land in a run."""

import json
import os
import stat
import subprocess
import sys
import time

import pytest
from conftest import HOST

from sim_vehicles.wire.codec import FrameCodec
from sim_vehicles.wire.dialect import mavlink as m
from sim_vehicles.wire.signing import Signing, read_key, write_key

os.environ.setdefault("MAVLINK20", "1")
from pymavlink import mavutil  # noqa: E402

KEY, OTHER = bytes(range(32)), bytes(range(1, 33))


def _pair(key_tx, key_rx, t=[1_800_000_000_000_000]):
    clock = lambda: t[0]  # noqa: E731
    tx = FrameCodec(255, 190, Signing(key_tx, clock) if key_tx else None)
    rx = FrameCodec(1, 1, Signing(key_rx, clock) if key_rx else None)
    return tx, rx


def test_codec_accepts_signed_and_names_each_rejection():
    hb = m.MAVLink_heartbeat_message(6, 8, 0, 0, 0, 3)
    tx, rx = _pair(KEY, KEY)
    frame = tx.encode(hb)
    assert frame[2] & 1 and len(frame) == 12 + 9 + 13
    assert len(rx.decode(frame)) == 1
    assert rx.decode(frame) == [] and rx.rejects.by_reason["replayed"] == 1  # the same frame again
    assert len(rx.decode(tx.encode(hb))) == 1  # a newer one is fine
    wrong, _ = _pair(OTHER, None)
    assert rx.decode(wrong.encode(hb)) == [] and rx.rejects.by_reason["bad_signature"] == 1
    plain, _ = _pair(None, None)
    assert rx.decode(plain.encode(hb)) == [] and rx.rejects.by_reason["unsigned"] == 1
    v1 = hb.pack(m.MAVLink(None, 255, 190), force_mavlink1=True)  # a frame that cannot carry a signature
    assert rx.decode(v1) == [] and rx.rejects.by_reason["mavlink1"] == 1
    old_tx = FrameCodec(255, 191, Signing(KEY, lambda: 1_800_000_000_000_000 - 120_000_000))  # a new stream 2 min old
    assert rx.decode(old_tx.encode(hb)) == [] and rx.rejects.by_reason["replayed"] == 2


def test_key_files_are_private(tmp_path):
    k = write_key(tmp_path / "k")
    assert stat.S_IMODE(k.stat().st_mode) == 0o600 and len(read_key(k)) == 32
    with pytest.raises(FileExistsError):
        write_key(k)
    os.chmod(k, 0o644)
    with pytest.raises(ValueError, match="open to other users"):
        read_key(k)
    r = subprocess.run([sys.executable, "-m", "mavtwin", "keygen", str(tmp_path / "k2")], capture_output=True, text=True)
    assert r.returncode == 0 and stat.S_IMODE((tmp_path / "k2").stat().st_mode) == 0o600


def _client(url, key=None):
    c = mavutil.mavlink_connection(url, source_system=200, source_component=190, dialect="ardupilotmega")
    if key is not None:
        c.setup_signing(key, sign_outgoing=True)
    return c


def _ack(c, timeout=1.5):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        c.mav.command_long_send(1, 1, m.MAV_CMD_REQUEST_MESSAGE, 0, m.MAVLINK_MSG_ID_AUTOPILOT_VERSION, 0, 0, 0, 0, 0, 0)
        msg = c.recv_match(type="COMMAND_ACK", blocking=True, timeout=0.3)
        if msg is not None:
            return msg
    return None


def test_signed_fleet_obeys_only_its_key_and_the_twin_flies_it(tmp_path, fleet_factory):
    from mavtwin.model.scenario import load
    from mavtwin.twin.physical import PhysicalUAVs
    from sim_vehicles.wire.tlog_read import read

    key_file = write_key(tmp_path / "fleet.key")
    fleet = fleet_factory(1, "--speedup", "4", "--signing-key", str(key_file))
    url = fleet.url(1)
    unsigned, wrong, right = _client(url), _client(url, read_key(key_file)[::-1]), _client(url, read_key(key_file))
    try:
        assert _ack(unsigned) is None and _ack(wrong) is None  # refused silently, as ArduPilot does
        ack = _ack(right)  # pymavlink's own signing implementation
        assert ack is not None and ack.result == m.MAV_RESULT_ACCEPTED
        assert right.mav.signing.sig_count > 0  # what it got back was signed and checked
    finally:
        for c in (unsigned, wrong, right):
            c.close()
    # the twin signs and checks: bring-up, a few slots, all over signed frames
    sc = load("paper")
    fl = PhysicalUAVs(sc, 1, 1, [url], None, log_dir=tmp_path / "log", signing_key_file=str(key_file))
    try:
        fl.home()
        fl.fly(fl.xy() + [[8.0, 0.0]])
        assert fl.fleet.sessions[0].codec.rejects.total == 0
    finally:
        fl.close(land=False)
    frames = read(tmp_path / "log" / "vehicle-01.tlog").frames
    assert frames and all(f.raw[2] & 1 for f in frames)  # telemetry and commands: every frame signed
    # replay: a captured twin command, resent byte for byte, is refused
    cmd = next(f.raw for f in frames if f.src == (255, 190) and f.msgid == m.MAVLINK_MSG_ID_COMMAND_LONG)
    import socket

    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    s.sendto(cmd, (HOST, fleet.base_port))
    s.close()
    time.sleep(0.3)
    rejected = fleet.stop()["vehicles"][0]["rejected"]
    assert rejected.get("unsigned", 0) > 0 and rejected.get("bad_signature", 0) > 0 and rejected.get("replayed", 0) >= 1


def test_the_key_never_lands_in_a_run(tmp_path):
    key_file = write_key(tmp_path / "k")
    hexkey = key_file.read_text().strip()
    run = tmp_path / "run"
    r = subprocess.run([sys.executable, "-m", "mavtwin", "train", "--physical", "1", "--steps", "6400", "--n-envs", "64",
                        "--signing-key", str(key_file), "--out", str(run)], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    res = json.loads((run / "result.json").read_text())
    assert res["training_traffic_bytes"] > 10_000  # it really flew, signed, over MAVLink
    key = bytes.fromhex(hexkey)
    for f in run.rglob("*"):
        if f.is_file():
            data = f.read_bytes()
            assert key not in data and hexkey.encode() not in data, f
