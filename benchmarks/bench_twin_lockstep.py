"""The twin's lockstep slot rate over UDP: K = 4 physical UAVs, and every world on MAVLink.

Scenario: mavtwin/scenarios/paper.toml (M = 4, tau = 1 s), sim_vehicles --lockstep,
LOCAL_POSITION_NED at 1 Hz, GLOBAL_POSITION_INT and BATTERY_STATUS at 0.2 Hz. Measured:
(a) PhysicalFleet.step alone, K = 4; (b) the Gymnasium env MixedFleetEnv(physical=4).step,
random actions, homing between episodes included; (c) training with every world on MAVLink
(``--mavlink-worlds all``): 128 worlds x K = 2 = 256 vehicles in 2 simulator fleets on one
clock, the DQN learning as usual; transitions/s from the first episode's end to the last (the
bring-up apart), and the frames lost and samples stale over the run, on paper.toml and again
on paper-shadowed.toml, whose physical UAVs report their users' rates every slot; (d) the bytes
per UAV-slot with and without those rate reports, in lockstep and free-running (5x), from two
training episodes at K = 2 on one MAVLink world. Baseline, same run: a
pymavlink (mavutil) client doing the (a) slot exchange (benchmarks/bench_lockstep.py);
ratio = twin / baseline.

    .venv/bin/python benchmarks/bench_twin_lockstep.py [--slots 2000] [--repeats 3] [--all-steps 128000] [--all-repeats 1]

``--all-repeats R`` runs (c) R times on each scenario, the two scenarios taking turns, and
prints the median with every run's figure: one run on a shared 2-core host moves by a third.
(c) also prints the CPU each transition took, in the trainer's process (its threads) and in
the simulator's, over the same window; with ``MAVTWIN_SPIN_US=0`` (no polls, which are
waiting), also the rate that much CPU allows on this machine's cores, a bound that no
overlap of the two can beat.

Both sides poll before they sleep in lockstep (``--spin-us``); ``MAVTWIN_SPIN_US=0`` measures
without it.
"""

from __future__ import annotations

import argparse
import os
import sys
import time

import numpy as np

sys.path.insert(0, os.path.dirname(__file__))
from _common import children_cpu_s, cpu_s, launch_fleet, median  # noqa: E402
from bench_lockstep import run_once as mavutil_baseline  # noqa: E402

from mavtwin.agent.dqn import DQNConfig, train  # noqa: E402
from mavtwin.envs.mixed_fleet import MixedFleetEnv  # noqa: E402
from sim_vehicles.wire.spin_wait import default_spin_us  # noqa: E402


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


def all_worlds_run(steps: int, scenario: str = "paper") -> dict:
    """Train with every world's K = 2 physical UAVs on MAVLink (256 vehicles)."""
    import json
    import tempfile

    stamps = []
    with tempfile.TemporaryDirectory() as d:
        cfg = DQNConfig(scenario=scenario, physical=2, delta=0.8, n_envs=128, mavlink_worlds=128, steps=steps, select_every=0,
                        checkpoint_every=10**9)
        r = train(cfg, run_dir=f"{d}/run", on_episode=lambda row: stamps.append((row["step"], time.perf_counter(), cpu_s(),
                                                                                 children_cpu_s("sim_vehicles"))))
        res = json.loads(open(f"{d}/run/result.json").read())
    (s0, t0, c0, q0), (s1, t1, c1, q1) = stamps[0], stamps[-1]
    st = res["training_staleness"]
    n = s1 - s0
    return {"tps": n / (t1 - t0), "tps_total": r.steps / r.seconds, "lost": sum(st["lost_frames"]),
            "trainer_us": 1e6 * (c1 - c0) / n, "sim_us": 1e6 * (q1 - q0) / n,
            "stale": sum(st["stale_slots"]) + sum(st.get("stale_reports", [])), "vehicle_slots": st["slots"] * 256, "seconds": r.seconds,
            "kb": res["training_traffic_bytes"] / 1000, "kj": res["training_energy_j"] / 1000,
            "priced_equal": res["priced_traffic_bytes"] == res["training_traffic_bytes"]}


def report_bytes(scenario: str, free: bool) -> dict:
    """Bytes per UAV-slot of two training episodes at K = 2 on one MAVLink world: in the slots
    phase alone, and over the whole run (bring-up, homing and landing included)."""
    import json
    import tempfile

    from mavtwin.agent.config import RunConfig
    from mavtwin.model.scenario import load
    from mavtwin.twin.physical import world_args

    fleet = launch_fleet(2, "--speedup", "5", *world_args(load(scenario))) if free else None
    try:
        with tempfile.TemporaryDirectory() as d:
            cfg = DQNConfig(scenario=scenario, physical=2, n_envs=16, mavlink_worlds=1, steps=1600, select_every=0,
                            learning_starts=256, batch_size=64)
            train(cfg, RunConfig(vehicles=tuple(fleet.urls)) if fleet else RunConfig(), run_dir=f"{d}/run")
            res = json.loads(open(f"{d}/run/result.json").read())
    finally:
        if fleet:
            fleet.stop()
    slots = res["training_measured_uav_slots"]
    return {"slot_b": res["training_cost_phases"]["slots"]["traffic_bytes"] / slots, "all_b": res["training_traffic_bytes"] / slots}


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--slots", type=int, default=2000)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--all-steps", type=int, default=128_000, help="transitions of the all-worlds run (0: skip it)")
    ap.add_argument("--all-repeats", type=int, default=1, help="all-worlds runs per scenario; the median is printed")
    args = ap.parse_args()
    if args.all_repeats < 1:
        ap.error(f"--all-repeats must be at least 1, got {args.all_repeats}")
    twin = [twin_run(args.slots) for _ in range(args.repeats)]
    base = [mavutil_baseline(4, args.slots) for _ in range(args.repeats)]
    f, e, b = median([r["fleet_sps"] for r in twin]), median([r["env_sps"] for r in twin]), median([r["slots_per_s"] for r in base])
    print(f"scenario: paper.toml, K=4 physical, lockstep over UDP, tau=1 s, {args.slots} slots, median of {args.repeats}; "
          f"both sides poll {default_spin_us()} us before they sleep (MAVTWIN_SPIN_US)")
    print(f"twin PhysicalFleet.step: {f:7.0f} slots/s   ratio to mavutil baseline {f / b:.2f}")
    print(f"twin env.step (K=4):     {e:7.0f} slots/s   ratio to mavutil baseline {e / b:.2f}")
    print(f"mavutil baseline:        {b:7.0f} slots/s")
    print(f"twin messages per slot (both directions, 4 vehicles): {median([r['msgs_per_slot'] for r in twin]):.2f}")
    scenarios = ("paper", "paper-shadowed") if args.all_steps else ()
    runs = {sc: [] for sc in scenarios}
    for _ in range(args.all_repeats):  # the scenarios take turns, so both see the same spells of the host
        for scenario in scenarios:
            runs[scenario].append(all_worlds_run(args.all_steps, scenario))
    for scenario, rs in runs.items():
        a = {k: median([r[k] for r in rs]) for k in ("tps", "tps_total", "seconds", "kb", "kj", "trainer_us", "sim_us")}
        reports = " with rate reports" if scenario != "paper" else ""
        each = " (runs: " + ", ".join(f"{r['tps']:.0f}" for r in rs) + ")" if len(rs) > 1 else ""
        print(f"--mavlink-worlds all, {scenario}{reports} (128 worlds x K=2 = 256 vehicles, 2 fleets, {args.all_steps} transitions, "
              f"{a['seconds']:.0f} s, median of {len(rs)}):")
        print(f"  {a['tps']:7.0f} transitions/s after bring-up{each} ({a['tps_total']:.0f} over the whole run)")
        cpu, spin = f"  CPU per transition: trainer {a['trainer_us']:.0f} us, simulator {a['sim_us']:.0f} us", default_spin_us()
        if spin:  # a poll is waiting, not work: no bound can be read off it
            print(f"{cpu}, their {spin} us polls included (MAVTWIN_SPIN_US=0 measures the work alone)")
        else:
            cpu_us = a["trainer_us"] + a["sim_us"]
            print(f"{cpu}; on {os.cpu_count()} cores that much CPU allows at most {os.cpu_count() * 1e6 / cpu_us:.0f} "
                  f"transitions/s, and each side alone (one Python thread) {1e6 / a['trainer_us']:.0f} and {1e6 / a['sim_us']:.0f}")
        print(f"  lost frames {sum(r['lost'] for r in rs)}, stale samples or reports {sum(r['stale'] for r in rs)} of "
              f"{sum(r['vehicle_slots'] for r in rs)} vehicle-slots")
        print(f"  measured on every physical UAV: {a['kb']:.1f} kB, {a['kj']:.1f} kJ (priced = measured: "
              f"{all(r['priced_equal'] for r in rs)})")
    print("bytes per UAV-slot, K=2 on one MAVLink world, 2 episodes (slots phase / whole run):")
    for free in (False, True):
        plain, shadowed = report_bytes("paper", free), report_bytes("paper-shadowed", free)
        print(f"  {'free-running 5x' if free else 'lockstep       '}: without rate reports {plain['slot_b']:6.1f} / {plain['all_b']:6.1f}   "
              f"with {shadowed['slot_b']:6.1f} / {shadowed['all_b']:6.1f}   ratio {shadowed['slot_b'] / plain['slot_b']:.2f} / "
              f"{shadowed['all_b'] / plain['all_b']:.2f}")


if __name__ == "__main__":
    main()
