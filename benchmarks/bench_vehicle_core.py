"""The simulator's cost per telemetry frame, in process: the vehicle core and the frame codec.

Scenario: 50 ArduPilot-flavour vehicles (quick boot), each asked for GLOBAL_POSITION_INT,
LOCAL_POSITION_NED and ATTITUDE at 10 Hz, armed and taken off to 5 m at t = 3 s, then flown
by a GUIDED velocity set-point every second (+-8 m/s east, alternating every 5 s), for 60 s
of vehicle time. Each vehicle is ticked at its own next event, as the real-time host does.
No socket: this is the per-frame work the host adds sendto to.

Baseline, same run: the same flight with every frame packed by pymavlink (``msg.pack``)
instead of ``FrameCodec.encode``; ratio = baseline time / codec time. Both must give the
same bytes: the SHA-256 over every frame is printed for each.

    .venv/bin/python benchmarks/bench_vehicle_core.py [--vehicles 50] [--seconds 60] [--repeats 3]
"""

from __future__ import annotations

import argparse
import hashlib
import os
import sys
import time

sys.path.insert(0, os.path.dirname(__file__))
from _common import median  # noqa: E402

from sim_vehicles.vehicle import Vehicle  # noqa: E402
from sim_vehicles.wire.codec import FrameCodec  # noqa: E402
from sim_vehicles.wire.dialect import mavlink as m  # noqa: E402

QUICK = {"SIM_EKF_ORIGIN_S": 1.0, "SIM_PREARM_S": 2.0, "SIM_LOCAL_POS_S": 1.0}
STREAMS = (m.MAVLINK_MSG_ID_GLOBAL_POSITION_INT, m.MAVLINK_MSG_ID_LOCAL_POSITION_NED, m.MAVLINK_MSG_ID_ATTITUDE)
STEP_US = 5_000


def _pymavlink_packer(sysid: int):
    mav = m.MAVLink(None, srcSystem=sysid, srcComponent=1)

    def pack(msg) -> bytes:
        buf = msg.pack(mav)
        mav.seq = (mav.seq + 1) % 256
        return buf
    return pack


def fly(n: int, seconds: float, codec: bool) -> dict:
    vehicles = [Vehicle(i + 1, params=QUICK) for i in range(n)]
    pack = [FrameCodec(i + 1, 1).encode if codec else _pymavlink_packer(i + 1) for i in range(n)]
    gcs = FrameCodec(255, 190)

    def command(v, msg, now):
        for x in gcs.decode(gcs.encode(msg)):
            v.receive(x, now)

    for v in vehicles:
        for msg_id in STREAMS:
            command(v, m.MAVLink_command_long_message(v.sysid, 1, m.MAV_CMD_SET_MESSAGE_INTERVAL, 0, msg_id, 1e5, 0, 0, 0, 0, 0), 0)
    digest, frames, due = hashlib.sha256(), 0, [0] * n
    end_us, now = int(seconds * 1e6), 0
    t0 = time.perf_counter()
    while now < end_us:
        now += STEP_US
        for i, v in enumerate(vehicles):
            told = False
            if now == 3_000_000:
                for cmd in ((m.MAV_CMD_DO_SET_MODE, 1, 4, 0), (m.MAV_CMD_COMPONENT_ARM_DISARM, 1, 0, 0), (m.MAV_CMD_NAV_TAKEOFF, 0, 0, 5)):
                    command(v, m.MAVLink_command_long_message(v.sysid, 1, cmd[0], 0, cmd[1], cmd[2], 0, 0, 0, 0, cmd[3]), now)
                told = True
            elif now > 10_000_000 and now % 1_000_000 == 0:
                vx = 8.0 if (now // 5_000_000) % 2 else -8.0
                command(v, m.MAVLink_set_position_target_local_ned_message(0, v.sysid, 1, 1, 0b110111000111, 0, 0, 0, vx, 0, 0,
                                                                          0, 0, 0, 0, 0), now)
                told = True
            if not told and now < due[i]:
                continue
            for msg in v.tick(now):
                digest.update(pack[i](msg))
                frames += 1
            due[i] = v.next_event_us()
    dt = time.perf_counter() - t0
    return {"us_per_frame": dt / frames * 1e6, "frames": frames, "digest": digest.hexdigest()[:16]}


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--vehicles", type=int, default=50)
    ap.add_argument("--seconds", type=float, default=60.0)
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args()
    ours = [fly(args.vehicles, args.seconds, True) for _ in range(args.repeats)]
    base = [fly(args.vehicles, args.seconds, False) for _ in range(args.repeats)]
    o, b = median([r["us_per_frame"] for r in ours]), median([r["us_per_frame"] for r in base])
    print(f"scenario: {args.vehicles} vehicles, 3 streams x 10 Hz, guided flight, {args.seconds:g} s of vehicle time, "
          f"in process, median of {args.repeats}")
    print(f"FrameCodec.encode:   {o:6.2f} us per frame ({ours[0]['frames']} frames, digest {ours[0]['digest']})")
    print(f"pymavlink msg.pack:  {b:6.2f} us per frame ({base[0]['frames']} frames, digest {base[0]['digest']})")
    print(f"ratio (pymavlink / codec): {b / o:.2f}; same bytes: {ours[0]['digest'] == base[0]['digest']}")


if __name__ == "__main__":
    main()
