"""Learning quality: the DQN's greedy physical-space return as a share of the static bound,
against the fly-to-placement heuristic and a random policy, over seeds.

Scenario: mavtwin/scenarios/paper.toml. Default configuration: all-physical (K = M, no twin
noise), 1M transitions, 128 batched envs, the 'tuned' preset; --preset paper runs the
paper's plain DQN for comparison.

    .venv/bin/python benchmarks/bench_learning.py [--seeds 0,1,2] [--steps 1000000] [--physical 4] [--delta 0] [--preset tuned|paper]
"""

from __future__ import annotations

import argparse
import statistics

import numpy as np

from mavtwin.agent.dqn import DQNConfig, train
from mavtwin.envs.batched import BatchedMixedFleet
from mavtwin.model.baselines import best_placement, heuristic_return
from mavtwin.model.scenario import load


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--seeds", default="0,1,2")
    ap.add_argument("--steps", type=int, default=1_000_000)
    ap.add_argument("--physical", type=int, default=4)
    ap.add_argument("--delta", type=float, default=0.0)
    ap.add_argument("--preset", default="tuned")
    args = ap.parse_args()
    sc = load("paper")
    p = best_placement(sc)
    bound = p.sum_rate * sc.episode.slots
    heur = heuristic_return(sc, p)
    env = BatchedMixedFleet(sc, 200, physical=sc.uavs.count, delta=0.0)
    env.reset(np.arange(200))
    rng, rnd = np.random.default_rng(0), np.zeros(200)
    for _ in range(sc.episode.slots):
        rnd += env.step(rng.integers(0, 4, (200, sc.uavs.count))).sum_rate
    print(f"scenario: paper.toml; K={args.physical}, delta={args.delta:g}, preset {args.preset}, {args.steps} transitions, 128 envs")
    print(f"static bound x slots: {bound:.0f};  heuristic {100 * heur / bound:.2f} %;  random {100 * rnd.mean() / bound:.2f} %")
    shares = []
    for seed in (int(s) for s in args.seeds.split(",")):
        cfg = DQNConfig.preset(args.preset, steps=args.steps, n_envs=128, physical=args.physical, delta=args.delta, seed=seed, mavlink_worlds=0)
        r = train(cfg)
        shares.append(100 * r.share_of_bound)
        print(f"seed {seed}: {shares[-1]:.2f} % of the bound ({r.seconds:.0f} s)", flush=True)
    print(f"median {statistics.median(shares):.2f} %, mean {statistics.mean(shares):.2f} %, vs heuristic {100 * heur / bound:.2f} %")


if __name__ == "__main__":
    main()
