"""Lockstep throughput: a pymavlink (mavutil) ground station drives 4 vehicles slot by slot.

Per slot: one velocity set-point to each vehicle, one advance request (1000 ms) to the
simulator component, its ACK, and for each vehicle a LOCAL_POSITION_NED stamped at the
slot's end (streams at 1 Hz, plus the 1 Hz heartbeat). Baseline: real time, where a 1 s slot
takes 1 s; the figure is slots/s, i.e. x real time.

    .venv/bin/python benchmarks/bench_lockstep.py [--vehicles 4] [--slots 2000] [--repeats 3]
"""

from __future__ import annotations

import argparse
import os
import sys
import time

sys.path.insert(0, os.path.dirname(__file__))
from _common import HOST, launch_fleet, median  # noqa: E402

os.environ.setdefault("MAVLINK20", "1")
from pymavlink import mavutil  # noqa: E402

from sim_vehicles.wire.dialect import CMD_LOCKSTEP_ADVANCE, SIM_COMPID, SIM_SYSID  # noqa: E402

m = mavutil.mavlink


def run_once(n: int, slots: int) -> dict:
    fleet = launch_fleet(n, "--lockstep")
    base = fleet.base_port
    try:
        clock = mavutil.mavlink_connection(f"udpout:{HOST}:{base - 1}", source_system=255, source_component=190)
        vehs = [mavutil.mavlink_connection(f"udpout:{HOST}:{base + k}", source_system=255, source_component=190) for k in range(n)]

        def advance(dt_ms):
            clock.mav.command_long_send(SIM_SYSID, SIM_COMPID, CMD_LOCKSTEP_ADVANCE, 0, dt_ms, 0, 0, 0, 0, 0, 0)
            while True:
                a = clock.recv_match(type="COMMAND_ACK", blocking=True, timeout=5)
                if a is None:
                    raise TimeoutError("no advance ACK")
                if a.command == CMD_LOCKSTEP_ADVANCE:
                    return a.result_param2

        for k, v in enumerate(vehs, 1):
            v.mav.heartbeat_send(6, 8, 0, 0, 0)
            v.mav.command_long_send(k, 1, m.MAV_CMD_SET_MESSAGE_INTERVAL, 0, m.MAVLINK_MSG_ID_LOCAL_POSITION_NED, 1e6, 0, 0, 0, 0, 0)
            v.mav.command_long_send(k, 1, m.MAV_CMD_DO_SET_MODE, 0, 1, 4, 0, 0, 0, 0, 0)
        advance(3000)
        for k, v in enumerate(vehs, 1):
            v.mav.command_long_send(k, 1, m.MAV_CMD_COMPONENT_ARM_DISARM, 0, 1, 0, 0, 0, 0, 0, 0)
            v.mav.command_long_send(k, 1, m.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, 0, 0, 0, 0, 5)
        advance(4000)
        for v in vehs:
            while v.recv_match(blocking=False) is not None:
                pass
        msgs = 0
        t0 = time.perf_counter()
        for i in range(slots):
            vx, vy = ((8, 0), (0, 8), (-8, 0), (0, -8))[(i // 5) % 4]
            for k, v in enumerate(vehs, 1):
                v.mav.set_position_target_local_ned_send(0, k, 1, 1, 0x0DC7, 0, 0, 0, vx, vy, 0, 0, 0, 0, 0, 0)
            end = advance(1000)
            for v in vehs:
                while True:
                    msg = v.recv_match(blocking=True, timeout=5)
                    if msg is None:
                        raise TimeoutError("slot telemetry missing")
                    msgs += 1
                    if msg.get_type() == "LOCAL_POSITION_NED" and msg.time_boot_ms >= end:
                        break
        dt = time.perf_counter() - t0
        return {"slots_per_s": slots / dt, "msgs_per_slot": msgs / slots}
    finally:
        fleet.stop()


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--vehicles", type=int, default=4)
    ap.add_argument("--slots", type=int, default=2000)
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args()
    runs = [run_once(args.vehicles, args.slots) for _ in range(args.repeats)]
    sps = median([r["slots_per_s"] for r in runs])
    print(f"scenario: {args.vehicles} vehicles, lockstep, 1000 ms slots, velocity set-points, LOCAL_POSITION_NED at 1 Hz; {args.slots} slots, median of {args.repeats}")
    print(f"lockstep slots/s: {sps:.0f}  (x real time: {sps:.0f})   vehicle msgs received per slot: {median([r['msgs_per_slot'] for r in runs]):.2f}")
    print("runs: " + ", ".join(f"{r['slots_per_s']:.0f}" for r in runs))


if __name__ == "__main__":
    main()
