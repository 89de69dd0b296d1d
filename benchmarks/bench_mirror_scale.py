"""Mirror scale: N vehicles streaming LOCAL_POSITION_NED at 10 Hz into one twin (real time).

Scenario: sim_vehicles (ArduPilot flavour, speedup 1) pinned to core 0, the twin
(PhysicalFleet, one session per vehicle) on core 1; 5 s warm-up, then a measured window.
Lost = gaps in the vehicles' sequence numbers, as the twin's traffic counters see them.
Baseline, same run: the pymavlink receive ceiling, i.e. how many such frames per second
pymavlink's parser decodes on this core with nothing else to do. Figure: received msg/s,
lost, and received / ceiling (the share of one core's parsing budget the stream needs).

    .venv/bin/python benchmarks/bench_mirror_scale.py [--vehicles 200] [--window 10] [--repeats 3]
"""

from __future__ import annotations

import argparse
import os
import sys
import time

sys.path.insert(0, os.path.dirname(__file__))
from _common import launch_fleet, median  # noqa: E402

from mavtwin.link.session import SessionConfig  # noqa: E402
from mavtwin.twin.fleet import PhysicalFleet  # noqa: E402
from sim_vehicles.wire.codec import FrameCodec  # noqa: E402
from sim_vehicles.wire.dialect import mavlink as m  # noqa: E402

HZ = 10.0


def pymavlink_ceiling(n: int = 20000) -> float:
    enc = FrameCodec(1, 1)
    frames = [enc.encode(m.MAVLink_local_position_ned_message(i, 1.0, 2.0, -5.0, 0.1, 0.2, 0.0)) for i in range(n)]
    mav = m.MAVLink(None, 255, 190)
    t0 = time.perf_counter()
    for f in frames:
        mav.parse_buffer(f)
    return n / (time.perf_counter() - t0)


def run_once(count: int, window: float) -> dict:
    fleet = launch_fleet(count, core=0)
    os.sched_setaffinity(0, {1})
    twin = PhysicalFleet(fleet.urls, None, SessionConfig(streams_hz=((m.MAVLINK_MSG_ID_LOCAL_POSITION_NED, HZ),)))
    try:
        time.sleep(5.0)
        def totals():
            return (sum(s.traffic.by_type_in["LOCAL_POSITION_NED"] for s in twin.sessions), sum(s.traffic.lost for s in twin.sessions))
        n0, lost0 = totals()
        t0 = time.monotonic()
        time.sleep(window)
        n1, lost1 = totals()
        dt = time.monotonic() - t0
        streaming = sum(1 for s in twin.sessions if s.traffic.by_type_in["LOCAL_POSITION_NED"] > 0)
        return {"rate": (n1 - n0) / dt, "expected": count * HZ, "lost": lost1 - lost0, "streaming": streaming}
    finally:
        twin.close(land=False)
        fleet.stop()


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--vehicles", type=int, default=200)
    ap.add_argument("--window", type=float, default=10.0)
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args()
    os.sched_setaffinity(0, {1})
    ceiling = median([pymavlink_ceiling() for _ in range(3)])
    runs = [run_once(args.vehicles, args.window) for _ in range(args.repeats)]
    rate = median([r["rate"] for r in runs])
    print(f"scenario: {args.vehicles} vehicles x LOCAL_POSITION_NED at {HZ:g} Hz into one twin, real time, {args.window:g} s window, median of {args.repeats}")
    print(f"vehicles streaming: {min(r['streaming'] for r in runs)}/{args.vehicles}")
    print(f"received: {rate:.0f} msg/s of {runs[0]['expected']:.0f} expected ({rate / runs[0]['expected']:.4f})")
    print(f"lost (sequence gaps): {', '.join(str(r['lost']) for r in runs)}")
    print(f"pymavlink receive ceiling (parse only, one core): {ceiling:.0f} msg/s; received / ceiling = {rate / ceiling:.3f}")


if __name__ == "__main__":
    main()
