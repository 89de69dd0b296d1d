"""The twin's lockstep slot rate with K = 4 physical UAVs over UDP, and messages per slot.

Scenario: mavtwin/scenarios/paper.toml (M = 4, tau = 1 s), all four UAVs physical
(sim_vehicles --lockstep), LOCAL_POSITION_NED at 1 Hz, GLOBAL_POSITION_INT and
BATTERY_STATUS at 0.2 Hz. Measured: (a) PhysicalFleet.step alone, (b) the Gymnasium env
MixedFleetEnv(physical=4).step, random actions. Baseline, same run: a pymavlink (mavutil)
client doing the same slot exchange (benchmarks/bench_lockstep.py); ratio = twin / baseline.

    .venv/bin/python benchmarks/bench_twin_lockstep.py [--slots 2000] [--repeats 3]
"""

from __future__ import annotations

import argparse
import os
import sys
import time

import numpy as np

sys.path.insert(0, os.path.dirname(__file__))
from _common import launch_fleet, median  # noqa: E402
from bench_lockstep import run_once as mavutil_baseline  # noqa: E402

from mavtwin.envs.mixed_fleet import MixedFleetEnv  # noqa: E402


def twin_run(slots: int) -> dict:
    fleet = launch_fleet(4, "--lockstep")
    env = MixedFleetEnv(physical=4, vehicles=fleet.urls, clock=fleet.clock_url)
    try:
        env.reset(seed=0)
        pf = env.fleet.fleet
        msgs0 = sum(s.traffic.msgs_in + s.traffic.msgs_out for s in pf.sessions)
        t0 = time.perf_counter()
        for i in range(slots):
            pf.step([(8.0, 0.0, 0.0) if (i // 5) % 2 else (-8.0, 0.0, 0.0)] * 4)
        fleet_sps = slots / (time.perf_counter() - t0)
        msgs = sum(s.traffic.msgs_in + s.traffic.msgs_out for s in pf.sessions) - msgs0
        acts = np.random.default_rng(0).integers(0, 256, slots)
        env.reset(seed=1)
        t0 = time.perf_counter()
        n = 0
        for a in acts:
            _, _, _, trunc, _ = env.step(int(a))
            n += 1
            if trunc:
                env.reset()
        env_sps = n / (time.perf_counter() - t0)
        return {"fleet_sps": fleet_sps, "env_sps": env_sps, "msgs_per_slot": msgs / slots}
    finally:
        env.close()
        fleet.stop()


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--slots", type=int, default=2000)
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args()
    twin = [twin_run(args.slots) for _ in range(args.repeats)]
    base = [mavutil_baseline(4, args.slots) for _ in range(args.repeats)]
    f, e, b = median([r["fleet_sps"] for r in twin]), median([r["env_sps"] for r in twin]), median([r["slots_per_s"] for r in base])
    print(f"scenario: paper.toml, K=4 physical, lockstep over UDP, tau=1 s, {args.slots} slots, median of {args.repeats}")
    print(f"twin PhysicalFleet.step: {f:7.0f} slots/s   ratio to mavutil baseline {f / b:.2f}")
    print(f"twin env.step (K=4):     {e:7.0f} slots/s   ratio to mavutil baseline {e / b:.2f}")
    print(f"mavutil baseline:        {b:7.0f} slots/s")
    print(f"twin messages per slot (both directions, 4 vehicles): {median([r['msgs_per_slot'] for r in twin]):.2f}")


if __name__ == "__main__":
    main()
