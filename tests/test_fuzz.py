"""Fuzzing: no input crashes a vehicle, and the streams keep their rates."""

import math
import random
import socket
import time

from conftest import HOST, command, connect, mavutil, wait_msg
from conftest import quick_vehicle as Vehicle  # the quick boot: ArduCopter's is tested apart

from sim_vehicles.fuzz import mutate, random_frames
from sim_vehicles.wire.codec import FrameCodec

m = mavutil.mavlink


def test_handlers_survive_random_wellformed_messages():
    """Every dialect message, aimed at the vehicle, with NaN/inf/extreme fields: no exception."""
    rng = random.Random(1234)
    v = Vehicle(1)
    codec = FrameCodec(1, 1)
    now = 3_000_000
    frames = random_frames(rng, 20_000, target_system=1)
    for i, frame in enumerate(frames):
        for msg in codec.decode(frame):
            v.receive(msg, now)
        now += rng.randrange(0, 20_000)
        for out in v.tick(now):
            FrameCodec(1, 1).encode(out)  # everything it answers must be packable
    s = v.state
    assert all(math.isfinite(x) for x in (s.x, s.y, s.z, s.vx, s.vy, s.vz))
    assert math.isfinite(v.battery.energy_j)
    # and it still obeys a sane command
    v.receive(m.MAVLink_command_long_message(1, 1, m.MAV_CMD_DO_SET_MODE, 0, 1, 4, 0, 0, 0, 0, 0), now)
    acks = [o for o in v.tick(now) if o.get_type() == "COMMAND_ACK"]
    assert acks[-1].result == m.MAV_RESULT_ACCEPTED and v.autopilot.mode.name == "GUIDED"


def test_udp_fuzz_keeps_stream_rates(fleet_factory):
    fleet = fleet_factory(2)
    conn = connect(fleet.url(1))
    command(conn, m.MAV_CMD_SET_MESSAGE_INTERVAL, m.MAVLINK_MSG_ID_ATTITUDE, 100_000)
    wait_msg(conn, "ATTITUDE")
    rng = random.Random(99)
    # Seeds aim at a foreign system: a mutation that leaves a frame intact would otherwise be
    # a genuine command (say, a new ATTITUDE rate). Well-formed frames aimed at the vehicle
    # itself are the in-process test above.
    seeds = random_frames(rng, 300, target_system=77)
    foreign = random_frames(rng, 300, target_system=78)
    raw = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sent, stamps, t0 = 0, [], time.monotonic()
    while time.monotonic() - t0 < 4.0:
        for _ in range(50):
            data = mutate(rng, rng.choice(seeds)) if rng.random() < 0.8 else rng.choice(foreign)
            raw.sendto(data, (HOST, fleet.base_port + rng.randrange(2)))
            sent += 1
        while (a := conn.recv_match(type="ATTITUDE", blocking=False)) is not None:
            stamps.append(a.time_boot_ms)
        time.sleep(0.01)
    # the clean 10 Hz stream, on the vehicle's clock, went on through the whole barrage, whole
    span_s = (stamps[-1] - stamps[0]) / 1000
    rate = (len(stamps) - 1) / span_s
    assert span_s >= 3.0 and 9.5 <= rate <= 10.01, (span_s, rate)
    assert fleet.alive()
    summary = fleet.stop()
    assert summary["handler_errors"] == []
    dropped = sum(sum(v["rejected"].values()) + v["ignored"].get("foreign_target", 0) for v in summary["vehicles"])
    assert sent > 5000 and dropped > 0.5 * sent


def test_fuzz_harness_short_run():
    """scripts/fuzz.py in small: vehicles and the twin's own port under fire, clean clients fine."""
    import json
    import subprocess
    import sys
    from pathlib import Path

    script = Path(__file__).resolve().parents[1] / "scripts" / "fuzz.py"
    r = subprocess.run([sys.executable, str(script), "--frames", "15000", "--min-seconds", "3", "--json"],
                       capture_output=True, text=True, timeout=180)
    out = json.loads(r.stdout)
    assert r.returncode == 0 and out["ok"], out
    assert out["frames"] >= 15000 and out["crashes"] == 0 and out["handler_errors"] == []
    assert all(sum(v.values()) > 0.5 * out["frames_per_target"][k] for k, v in out["rejected"].items())
    assert sum(out["twin_rejected"].values()) > 0.5 * out["frames_per_target"]["twin"]
    assert out["commands_answered"] == out["commands_asked"] > 0
    assert out["twin_rates_sane"] and sum(out["twin_report_drops"].values()) > 100  # forged reports, dropped and counted
