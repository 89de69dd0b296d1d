"""The batched twin through every RL library's interface, side by side in one run.

Scenario: mavtwin/scenarios/paper.toml (N=100, M=4), K=2 physical UAVs on the in-process
ideal backend + 2 virtual at delta=0.8 (per-pair noise), 128 worlds, random actions drawn
before any timer starts. Figures are transitions/s, medians over ``--repeats`` runs.

**The named baseline** is the trainer's own batched throughput: ``MixedWorlds.step``, the
call ``mavtwin train`` makes each step, on headings (128, 4). Rows:
- the Gymnasium vector env, ``gym.make_vec("mavtwin/MixedFleet-v0", num_envs=128)`` (goal:
  >= 0.8x the trainer's);
- Gymnasium's ``SyncVectorEnv`` of 128 single envs, same autoreset mode (goal: the vector
  env >= 10x it);
- the PettingZoo parallel env (one world, a dict of 4 headings a step);
- the SB3 VecEnv (``make_sb3_vec_env(128)``) against SB3's ``DummyVecEnv`` of 128 single
  envs, random actions;
- SB3's DQN learning over each of the two (same hyperparameters: SB3's defaults but
  ``learning_starts`` 1000, ``train_freq`` 1, ``gradient_steps`` 1, a 50k replay), whole
  ``learn`` calls timed.

    .venv/bin/python benchmarks/bench_vector.py [--repeats 3] [--dqn-steps 32768]
"""

from __future__ import annotations

import argparse
import os
import sys
import time

import gymnasium as gym
import numpy as np
import torch

sys.path.insert(0, os.path.dirname(__file__))
from _common import median  # noqa: E402

import mavtwin  # noqa: E402, F401  (registers the env)
from mavtwin.envs.worlds import MixedWorlds  # noqa: E402
from mavtwin.model import motion  # noqa: E402
from mavtwin.model.scenario import load  # noqa: E402

ENVS, K, DELTA = 128, 2, 0.8
KW = {"physical": K, "delta": DELTA, "backend": "ideal"}


def rate(steps_per_call: int, calls: int, fn) -> float:
    t0 = time.perf_counter()
    for i in range(calls):
        fn(i)
    return steps_per_call * calls / (time.perf_counter() - t0)


def trainer(sc, heads) -> float:
    w = MixedWorlds(sc, ENVS, physical=K, delta=DELTA)
    w.reset(np.arange(ENVS))
    return rate(ENVS, len(heads), lambda i: w.step(heads[i]))


def vector(joint) -> float:
    env = gym.make_vec("mavtwin/MixedFleet-v0", num_envs=ENVS, vectorization_mode="vector_entry_point", **KW)
    env.reset(seed=0)
    return rate(ENVS, len(joint), lambda i: env.step(joint[i]))


def sync(joint) -> float:
    env = gym.make_vec("mavtwin/MixedFleet-v0", num_envs=ENVS, vectorization_mode="sync",
                       vector_kwargs={"autoreset_mode": gym.vector.AutoresetMode.SAME_STEP}, **KW)
    env.reset(seed=0)
    return rate(ENVS, len(joint), lambda i: env.step(joint[i]))


def pettingzoo(heads) -> float:
    from mavtwin.envs.parallel import parallel_env

    env = parallel_env(**KW)
    env.reset(seed=0)
    acts = [{f"uav_{j}": int(h[j]) for j in range(4)} for h in heads[:, 0]]

    def one(i):
        if not env.agents:
            env.reset()
        env.step(acts[i])
    return rate(1, len(acts), one)


def sb3_pair():
    from stable_baselines3.common.vec_env import DummyVecEnv

    from mavtwin.envs.sb3_vec import make_sb3_vec_env

    return (("SB3 VecEnv over the batched worlds", lambda: make_sb3_vec_env(ENVS, **KW)),
            ("SB3 DummyVecEnv of single envs", lambda: DummyVecEnv([lambda: gym.make("mavtwin/MixedFleet-v0", **KW)
                                                                     for _ in range(ENVS)])))


def sb3_random(make, joint) -> float:
    env = make()
    env.seed(0)
    env.reset()
    return rate(ENVS, len(joint), lambda i: env.step(joint[i]))


def sb3_dqn(make, steps: int) -> float:
    from stable_baselines3 import DQN

    torch.manual_seed(0)
    model = DQN("MlpPolicy", make(), learning_starts=1000, buffer_size=50_000, train_freq=1, gradient_steps=1, seed=0, verbose=0)
    t0 = time.perf_counter()
    model.learn(steps)
    return steps / (time.perf_counter() - t0)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=3, help="runs per row; medians are printed (default 3)")
    ap.add_argument("--calls", type=int, default=400, help="steps of the 128 worlds per timed run (default 400)")
    ap.add_argument("--dqn-steps", type=int, default=32_768, help="transitions of each SB3 DQN learn call (default 32768)")
    args = ap.parse_args()
    torch.set_num_threads(1)
    sc = load("paper")
    rng = np.random.default_rng(0)
    heads = rng.integers(0, 4, (args.calls, ENVS, sc.uavs.count))
    joint = motion.encode(heads)
    (ours, make_ours), (theirs, make_theirs) = sb3_pair()
    few = max(20, args.calls // 10)  # the per-env loops are slow: fewer calls
    jobs = {"trainer's MixedWorlds.step (baseline)": lambda: trainer(sc, heads),
            "Gymnasium vector env (make_vec)": lambda: vector(joint),
            "Gymnasium SyncVectorEnv of single envs": lambda: sync(joint[:few]),
            "PettingZoo parallel env (1 world)": lambda: pettingzoo(heads[: max(200, args.calls)]),
            ours + ", random actions": lambda: sb3_random(make_ours, joint),
            theirs + ", random actions": lambda: sb3_random(make_theirs, joint[:few]),
            ours + ", SB3 DQN learning": lambda: sb3_dqn(make_ours, args.dqn_steps),
            theirs + ", SB3 DQN learning": lambda: sb3_dqn(make_theirs, args.dqn_steps)}
    jobs["trainer's MixedWorlds.step (baseline)"]()  # warm-up: imports, caches (the static placement)
    runs: dict[str, list[float]] = {name: [] for name in jobs}
    for _ in range(args.repeats):  # round robin, so that a slow spell of the machine hits every row alike
        for name, job in jobs.items():
            runs[name].append(job())
    rows = {name: median(v) for name, v in runs.items()}

    base = rows["trainer's MixedWorlds.step (baseline)"]
    print(f"scenario: {sc.name} (mavtwin/scenarios/paper.toml), K={K} physical (ideal backend) + {sc.uavs.count - K} virtual, "
          f"delta={DELTA} per-pair noise, {ENVS} worlds, random actions; torch threads 1; median of {args.repeats}")
    print("| interface | transitions/s | vs the trainer's |")
    print("| --- | ---: | ---: |")
    for name, v in rows.items():
        print(f"| {name} | {v:,.0f} | {v / base:.2f}x |")
    print(f"vector env / SyncVectorEnv: {rows['Gymnasium vector env (make_vec)'] / rows['Gymnasium SyncVectorEnv of single envs']:.1f}x")
    print(f"SB3 VecEnv / DummyVecEnv, random actions: {rows[ours + ', random actions'] / rows[theirs + ', random actions']:.1f}x; "
          f"under SB3's DQN: {rows[ours + ', SB3 DQN learning'] / rows[theirs + ', SB3 DQN learning']:.2f}x")


if __name__ == "__main__":
    main()
