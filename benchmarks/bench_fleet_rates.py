"""Real-time hosting capacity: one sim_vehicles process pinned to one core, N vehicles, each
asked for 10 Hz streams. Baseline: the requested rate; the figure is achieved / requested.

Scenario: ArduPilot flavour, speedup 1; each vehicle streams GLOBAL_POSITION_INT,
LOCAL_POSITION_NED and ATTITUDE at 10 Hz plus HEARTBEAT at 1 Hz. The counter runs in a
separate process on the other core and reads only MAVLink 2 headers (sysid, msgid), so it
is not the bottleneck.

    .venv/bin/python benchmarks/bench_fleet_rates.py [--counts 200,500,1000] [--window 10] [--repeats 3]
"""

from __future__ import annotations

import argparse
import os
import socket
import sys
import time
from collections import Counter

sys.path.insert(0, os.path.dirname(__file__))
from _common import HOST, launch_fleet, median  # noqa: E402

os.environ.setdefault("MAVLINK20", "1")
from pymavlink.dialects.v20 import ardupilotmega as m  # noqa: E402

STREAMS = (m.MAVLINK_MSG_ID_GLOBAL_POSITION_INT, m.MAVLINK_MSG_ID_LOCAL_POSITION_NED, m.MAVLINK_MSG_ID_ATTITUDE)
RATE_HZ = 10.0


def run_once(count: int, window: float, warmup: float = 3.0) -> dict:
    fleet = launch_fleet(count, core=0)
    base = fleet.base_port
    os.sched_setaffinity(0, {1})
    try:
        sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        sock.bind((HOST, 0))
        sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 8 << 20)
        mav = m.MAVLink(None, 255, 190)
        for k in range(1, count + 1):
            for msg_id in STREAMS:
                sysid = (k - 1) % 250 + 1  # past 250 vehicles the simulator hosts a further fleet of 250 system ids
                frame = m.MAVLink_command_long_message(sysid, 1, m.MAV_CMD_SET_MESSAGE_INTERVAL, 0, msg_id, 1e6 / RATE_HZ, 0, 0, 0, 0, 0).pack(mav)
                sock.sendto(frame, (HOST, base + k - 1))
        sock.settimeout(0.2)
        counts: Counter = Counter()
        t_start = time.monotonic()
        t_count = t_start + warmup
        while True:
            now = time.monotonic()
            if now >= t_count + window:
                break
            try:
                data = sock.recv(4096)
            except socket.timeout:
                continue
            if now >= t_count and len(data) >= 10 and data[0] == 0xFD:
                msgid = data[7] | data[8] << 8 | data[9] << 16
                counts[msgid] += 1
        requested = count * len(STREAMS) * RATE_HZ * window
        achieved = sum(counts[i] for i in STREAMS)
        return {"achieved_hz": achieved / window, "requested_hz": requested / window, "ratio": achieved / requested}
    finally:
        fleet.stop()


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--counts", default="200,500,1000")
    ap.add_argument("--window", type=float, default=10.0)
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args()
    print(f"scenario: sim_vehicles on 1 core, {len(STREAMS)} streams x {RATE_HZ:g} Hz per vehicle, {args.window:g} s window, median of {args.repeats}")
    print(f"{'vehicles':>8}  {'requested msg/s':>15}  {'achieved msg/s':>14}  {'achieved/requested':>18}")
    for n in (int(x) for x in args.counts.split(",")):
        runs = [run_once(n, args.window) for _ in range(args.repeats)]
        r = median([x["ratio"] for x in runs])
        print(f"{n:>8}  {runs[0]['requested_hz']:>15.0f}  {median([x['achieved_hz'] for x in runs]):>14.0f}  {r:>18.4f}", flush=True)


if __name__ == "__main__":
    main()
