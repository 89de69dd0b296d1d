"""Fleet size: what training costs and reaches as M grows, M = 2, 4, 8, 16, 32.

Scenario: the paper scenario with M UAVs (same area, users, channel: packaged paper-m8,
paper-m16, paper-m32; M = 2 is paper with uavs.count = 2). All-physical (K = M, no twin
noise), the factored head, 128 batched envs, one torch thread, the 'tuned' preset unless
``--set`` says otherwise. The budget grows linearly in M: ``--per-uav`` transitions per UAV
(default 250k, so M = 4 gets the main job's 1M); ``--preset`` as ``mavtwin train``'s.

Per M it prints:
- transitions/s over the whole run, and microseconds per transition and per UAV-slot;
- the time of one gradient step (batch 256), measured on its own with a full buffer;
- the wall time until a greedy rollout first reached the heuristic's return (the snapshot
  selector's rollouts, every ``select_every`` transitions), or "not reached";
- the final share of the static bound, beside the heuristic's, the greedy planner's and the
  trajectory planner's.
The baseline is M = 4, the paper's fleet: each per-transition time is also given as a ratio to
it, beside M / 4 (what near-linear growth would give).

    .venv/bin/python benchmarks/bench_fleet_size.py [--sizes 2,4,8,16,32] [--per-uav 250000] [--preset quality] [--set credit=marginal]
"""

from __future__ import annotations

import argparse
import ast
import dataclasses
import tempfile
import time
from pathlib import Path

import numpy as np
import torch

from mavtwin.agent.dqn import DQNConfig, RunConfig, train
from mavtwin.agent.learner import Agent
from mavtwin.model.baseline_table import named_baselines
from mavtwin.model.baselines import best_placement
from mavtwin.model.scenario import load
from mavtwin.model.trajectory_plan import Trajectory

SCENARIOS = {2: "paper", 4: "paper", 8: "paper-m8", 16: "paper-m16", 32: "paper-m32"}


def scenario(m: int):
    sc = load(SCENARIOS.get(m, "paper"))
    return sc if sc.uavs.count == m else sc.replace(uavs__count=m)


def grad_step_ms(cfg: DQNConfig, sc, repeats: int = 200) -> float:
    """Median time of one TD update with a full buffer of random transitions."""
    torch.set_num_threads(1)
    agent = Agent(cfg, sc)
    rng, m = np.random.default_rng(0), sc.uavs.count
    n = max(cfg.learning_starts, cfg.batch_size * 8)  # learn() waits for learning_starts transitions
    obs = agent.qnet.inputs(torch.as_tensor(rng.random((n, 2 * m)), dtype=torch.float32))  # what the replay keeps
    agent.replay.add(obs, torch.as_tensor(rng.integers(0, 4, (n, m))), torch.rand(agent.replay.ret[:n].shape), obs.roll(1, 0), torch.full((n,), 0.9))
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        agent.learn()
        times.append((time.perf_counter() - t0) / cfg.grad_steps)
    return 1000 * float(np.median(times))


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--sizes", default="2,4,8,16,32")
    ap.add_argument("--per-uav", type=int, default=250_000, help="transitions per UAV (the budget is linear in M)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--preset", default="tuned", help="tuned, quality or paper (the paper's joint head stops at M = 8)")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="a DQNConfig field (repeatable)")
    args = ap.parse_args()
    over = {}
    for kv in args.set:
        k, _, v = kv.partition("=")
        try:
            over[k] = ast.literal_eval(v)
        except (ValueError, SyntaxError):
            over[k] = v
    sizes = [int(s) for s in args.sizes.split(",")]
    print(f"all-physical, preset {args.preset}, 128 envs, 1 thread, seed {args.seed}, {args.per_uav} transitions per UAV, "
          f"overrides {over or 'none'}")
    rows = []
    for m in sizes:
        sc = scenario(m)
        bound = best_placement(sc).sum_rate * sc.episode.slots
        base = named_baselines(sc)
        cfg = DQNConfig.preset(args.preset, **{"scenario": SCENARIOS.get(m, "paper"), "steps": args.per_uav * m, "physical": m,
                                               "delta": 0.0, "mavlink_worlds": 0, "seed": args.seed, **over})
        if sc.uavs.count != load(cfg.scenario).uavs.count:  # no packaged file for this M: a variant of paper
            path = Path(tempfile.mkdtemp()) / f"paper-m{m}.toml"
            path.write_text(f'base = "paper"\n[uavs]\ncount = {m}\n')
            cfg = dataclasses.replace(cfg, scenario=str(path))
        gs = grad_step_ms(cfg, sc)
        r = train(cfg, RunConfig(threads=1))
        reach = next((s["seconds"] for s in r.selections if s["score"] >= base["heuristic"]), None)
        rows.append((m, r, gs, reach, 100 * base["heuristic"] / bound, 100 * base["greedy"] / bound, 100 * base[Trajectory.name] / bound))
        print(f"M={m}: {r.steps} transitions in {r.seconds:.0f} s, {100 * r.share_of_bound:.2f} % of the bound", flush=True)
    ref = next((row for row in rows if row[0] == 4), rows[0])
    us_ref = 1e6 * ref[1].seconds / ref[1].steps
    print("\n| M | budget (transitions) | transitions/s | us per transition (ratio to M=4; M/4) | us per UAV-slot | gradient step, ms "
          "| wall to the heuristic | final share | heuristic | greedy planner | trajectory planner |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |")
    for m, r, gs, reach, heur, greedy, traj in rows:
        us = 1e6 * r.seconds / r.steps
        print(f"| {m} | {r.steps} | {r.steps / r.seconds:.0f} | {us:.1f} ({us / us_ref:.2f}; {m / ref[0]:.2f}) | {us / m:.2f} | {gs:.2f} "
              f"| {'not reached' if reach is None else f'{reach:.0f} s'} | {100 * r.share_of_bound:.2f} % | {heur:.2f} % | {greedy:.2f} % "
              f"| {traj:.2f} % |")


if __name__ == "__main__":
    main()
