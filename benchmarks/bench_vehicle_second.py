"""What a simulated vehicle costs the simulator per second of its flight, in process: in the
slots (a velocity set-point a second, a new heading each time) and while it homes (a GUIDED
position target 400 m off, which the autopilot's position law flies in 10 Hz substeps).

Scenario: 32 ArduPilot-flavour vehicles (quick boot), taken off to 30 m, each asked for
LOCAL_POSITION_NED at 1 Hz and GLOBAL_POSITION_INT and BATTERY_STATUS at 0.2 Hz (the twin's
streams), ticked once a second of vehicle time as lockstep ticks them; 60 s of each flight.
No socket and no encoding: the vehicle core alone. Baseline, same run: the slots' flight;
ratio = homing / slots. Times 256 vehicles: the CPU a lockstep fleet of every world on
MAVLink (128 x K = 2) needs per second of vehicle time.

    .venv/bin/python benchmarks/bench_vehicle_second.py [--vehicles 32] [--seconds 60] [--repeats 3]
"""

from __future__ import annotations

import argparse
import math
import os
import random
import sys
import time

sys.path.insert(0, os.path.dirname(__file__))
from _common import median  # noqa: E402

from mavtwin.run import provenance  # noqa: E402
from sim_vehicles.vehicle import Vehicle  # noqa: E402
from sim_vehicles.wire.codec import FrameCodec  # noqa: E402
from sim_vehicles.wire.dialect import mavlink as m  # noqa: E402

QUICK = {"SIM_EKF_ORIGIN_S": 1.0, "SIM_PREARM_S": 2.0, "SIM_LOCAL_POS_S": 1.0, "SIM_TKOFF_DELAY_S": 0.0}
S = 1_000_000
GCS = FrameCodec(255, 190)


def _send(v: Vehicle, msg, now: int) -> None:
    for x in GCS.decode(GCS.encode(msg)):
        v.receive(x, now)


def _airborne(n: int) -> tuple[list[Vehicle], int]:
    vs = [Vehicle(i + 1, params=QUICK) for i in range(n)]
    for v in vs:
        for msg_id, us in ((m.MAVLINK_MSG_ID_LOCAL_POSITION_NED, 1e6), (m.MAVLINK_MSG_ID_GLOBAL_POSITION_INT, 5e6),
                           (m.MAVLINK_MSG_ID_BATTERY_STATUS, 5e6)):
            _send(v, m.MAVLink_command_long_message(v.sysid, 1, m.MAV_CMD_SET_MESSAGE_INTERVAL, 0, msg_id, us, 0, 0, 0, 0, 0), 0)
    now = 0
    for t in range(1, 40):
        now = t * S // 2
        for v in vs:
            if now == 3 * S:
                for c, p1, p2, p7 in ((m.MAV_CMD_DO_SET_MODE, 1, 4, 0), (m.MAV_CMD_COMPONENT_ARM_DISARM, 1, 0, 0),
                                      (m.MAV_CMD_NAV_TAKEOFF, 0, 0, 30)):
                    _send(v, m.MAVLink_command_long_message(v.sysid, 1, c, 0, p1, p2, 0, 0, 0, 0, p7), now)
            v.tick(now)
    return vs, now


def fly(kind: str, n: int, seconds: int, seed: int = 0) -> float:
    """µs of CPU per vehicle-second, ``kind`` "slots" or "homing"."""
    vs, now = _airborne(n)
    rng = random.Random(seed)
    t0 = time.perf_counter()
    for s in range(seconds):
        now += S
        for v in vs:
            if kind == "slots":
                a = rng.choice((0, 1, 2, 3)) * math.pi / 2
                _send(v, m.MAVLink_set_position_target_local_ned_message(0, v.sysid, 1, 1, 0b110111000111, 0, 0, 0, 10 * math.cos(a),
                                                                        10 * math.sin(a), 0, 0, 0, 0, 0, 0), now - S)
            elif s % 20 == 0:  # out and back: a long homing each way
                _send(v, m.MAVLink_set_position_target_local_ned_message(0, v.sysid, 1, 1, 0b110111111000, 400.0 if s % 40 == 0 else 0.0,
                                                                        0, -30, 0, 0, 0, 0, 0, 0, 0, 0), now - S)
            v.tick(now)
    return (time.perf_counter() - t0) / (n * seconds) * 1e6


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--vehicles", type=int, default=32)
    ap.add_argument("--seconds", type=int, default=60)
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args()
    print(provenance.line())
    slots, homing = [], []
    for _ in range(args.repeats):  # round-robin: both sides see the same spells of the machine
        slots.append(fly("slots", args.vehicles, args.seconds))
        homing.append(fly("homing", args.vehicles, args.seconds))
    s, h = median(slots), median(homing)
    print(f"scenario: {args.vehicles} ardupilot vehicles at 30 m, the twin's streams, ticked once a vehicle-second, "
          f"{args.seconds} s, in process, median of {args.repeats}")
    print(f"in the slots (baseline): {s:6.0f} us of CPU per vehicle-second; x 256 vehicles: {256 * s / 1e3:.0f} ms per second of flight")
    print(f"homing:                  {h:6.0f} us of CPU per vehicle-second; x 256 vehicles: {256 * h / 1e3:.0f} ms; "
          f"ratio to the slots {h / s:.2f}")


if __name__ == "__main__":
    main()
