"""Virtual fleet throughput: BatchedMixedFleet vs the single Gymnasium env loop, same math.

Scenario: mavtwin/scenarios/paper.toml (N=100, M=4), K=2 noiseless + 2 virtual UAVs at
delta=0.8, per-pair noise, random actions. Baseline: MixedFleetEnv(backend="ideal") stepped
in a Python loop (the same functions with one env). Figure: transitions/s and the ratio.
Then the same batched core on mavtwin/scenarios/paper-shadowed.toml, whose physical UAVs
report their rates (in-process: the true world's loss maps, bilinear) and whose virtual UAVs
use the twin's model: its transitions/s and the ratio to paper's, measured in the same run.

    .venv/bin/python benchmarks/bench_batched_env.py [--envs 256] [--repeats 5]
"""

from __future__ import annotations

import argparse
import os
import sys
import time

import numpy as np

sys.path.insert(0, os.path.dirname(__file__))
from _common import median  # noqa: E402

from mavtwin.envs.batched import BatchedMixedFleet  # noqa: E402
from mavtwin.envs.mixed_fleet import MixedFleetEnv  # noqa: E402
from mavtwin.model.scenario import load  # noqa: E402


def single(sc, steps: int) -> float:
    env = MixedFleetEnv(sc, physical=2, delta=0.8, backend="ideal")
    env.reset(seed=0)
    acts = np.random.default_rng(0).integers(0, 256, steps)
    t0 = time.perf_counter()
    for a in acts:
        _, _, _, trunc, _ = env.step(int(a))
        if trunc:
            env.reset()
    return steps / (time.perf_counter() - t0)


def batched(sc, n_envs: int, steps: int) -> float:
    b = BatchedMixedFleet(sc, n_envs, physical=2, delta=0.8)
    b.reset(np.arange(n_envs))
    acts = np.random.default_rng(0).integers(0, 4, (steps, n_envs, sc.uavs.count))
    t0 = time.perf_counter()
    for a in acts:
        b.step(a)
    return steps * n_envs / (time.perf_counter() - t0)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--envs", type=int, default=256)
    ap.add_argument("--repeats", type=int, default=5)
    args = ap.parse_args()
    sc = load("paper")
    s = [single(sc, 3000) for _ in range(args.repeats)]
    b = [batched(sc, args.envs, 200) for _ in range(args.repeats)]
    print(f"scenario: {sc.name} (mavtwin/scenarios/paper.toml), K=2 + 2 virtual, delta=0.8 per-pair noise; median of {args.repeats}")
    print(f"single env loop:      {median(s):>10.0f} transitions/s")
    print(f"batched, {args.envs:>4} envs:   {median(b):>10.0f} transitions/s")
    print(f"ratio batched/single: {median(b) / median(s):>10.1f}x")
    w = [batched(load("paper-shadowed"), args.envs, 200) for _ in range(args.repeats)]
    print(f"batched on paper-shadowed (physical rates measured in the true world): {median(w):>10.0f} transitions/s, "
          f"{median(w) / median(b):.2f}x paper's")


if __name__ == "__main__":
    main()
