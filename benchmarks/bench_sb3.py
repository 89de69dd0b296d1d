"""Training speed and return against Stable-Baselines3's DQN, same hyperparameters, same run.

Scenario: mavtwin/scenarios/paper.toml, K = 2 physical + 2 virtual at delta = 0.8
(per-pair noise), physical UAVs on the in-process ideal backend (no MAVLink: SB3 cannot
batch MAVLink worlds), reward scaled by the static bound for learning. Every agent gets:
joint 4^M head, MLP 256-256 ReLU, Adam 5e-4, Huber loss, clip 10, gamma 0.9, one-step
targets, no double DQN, batch 256, replay 200k, learning starts 5k, one gradient step per
64 transitions, target copy every 32k transitions, epsilon 1 -> 0.02 over 30 % on the joint
action. The static bound (the reward scale) is computed before any timer starts.

Paths:
- ``mavtwin (matched)``: ``train(cfg)`` over ``BatchedMixedFleet``, 128 envs per call.
- ``mavtwin (matched, bf16)``: the same, with ``precision='bf16'``: the gradient steps'
  hidden-layer products in bfloat16 by the hand-derived gradient (``agent/td_step.py``).
  Same hyperparameters, transitions and evaluation; a different arithmetic, so its return
  is reported beside the fp32 one.
- ``SB3, 1 env``: SB3's usual set-up, one ``mavtwin/MixedFleet-v0`` (backend ideal),
  train_freq 64, gradient_steps 1. **The named baseline** of the speed ratio.
- ``SB3, 128 envs``: a DummyVecEnv of 128 such envs, train_freq 1, gradient_steps 2.
- ``SB3, batched VecEnv``: the same SB3 agent over ``mavtwin.envs.sb3_vec``'s VecEnv, 128
  batched worlds stepped in one call (the reward scaled by Gymnasium's vector
  ``TransformReward``). Against ``mavtwin (matched)`` it compares trainers, not env loops.
- ``mavtwin (tuned)``: the default preset (factored head, double DQN, n = 3, snapshot
  selection), for the return it reaches at the same budget.

Return: greedy, noiseless physical-space episode from the hangar, as a share of 50 x the
static bound. Figures are medians over the seeds.

Ceiling: each run's time in its training calls (SB3's ``model.train``, mavtwin's
``Agent.learn``: replay sampling and the gradient steps) is measured too. At matched
hyperparameters that is the same work for every agent (batches of 256 through the same MLP,
one per 64 transitions), so SB3's one-env time over mavtwin's training time is the most
mavtwin could reach with its env and acting made free.

Threads: every agent runs under the same torch thread count (``--threads``, default 1, the
trainer's default; SB3 is given ``torch.set_num_threads`` of the same).

``--hyper sb3-defaults`` instead gives both agents SB3's own DQN defaults (lr 1e-4, batch
32, replay 1M, learning starts 100, gamma 0.99, one gradient step per 4 transitions, target
copy every 10k, epsilon 1 -> 0.05 over 10 %, MLP 64-64), the set-up SB3's users get.

    .venv/bin/python benchmarks/bench_sb3.py [--steps 200000] [--seeds 0,1,2] [--hyper matched|sb3-defaults] [--threads 1]
"""

from __future__ import annotations

import argparse
import statistics
import time
from dataclasses import replace

import gymnasium as gym
import torch

import mavtwin  # noqa: F401  (registers the env)
from mavtwin.agent.dqn import DQNConfig, RunConfig, train
from mavtwin.agent.learner import Agent
from mavtwin.model.baselines import best_placement
from mavtwin.model.scenario import load

K, DELTA, ENVS = 2, 0.8, 128
THREADS = [1]
GRAD_SHARE: dict[int, list[float]] = {}
"""Per SB3 env count: the share of its run spent in training calls."""
LEARN_S: dict[str, list[float]] = {}
"""Per mavtwin agent: seconds spent in ``Agent.learn`` (replay sampling, gradient steps)."""


def matched(steps: int, seed: int) -> DQNConfig:
    return DQNConfig(physical=K, delta=DELTA, seed=seed, steps=steps, n_envs=ENVS, head="joint", double=False,
                     n_step=1, gamma=0.9, lr=5e-4, batch_size=256, buffer_size=200_000, learning_starts=5_000,
                     grad_steps=2, target_every=500, eps_fraction=0.3, eps_per_uav=False, select_every=0, mavlink_worlds=0)


def sb3_defaults(steps: int, seed: int) -> DQNConfig:
    return DQNConfig(physical=K, delta=DELTA, seed=seed, steps=steps, n_envs=ENVS, head="joint", double=False,
                     n_step=1, gamma=0.99, lr=1e-4, batch_size=32, buffer_size=1_000_000, learning_starts=100,
                     grad_steps=ENVS // 4, target_every=10_000 // 4, eps_fraction=0.1, eps_end=0.05, hidden=64,
                     eps_per_uav=False, select_every=0, mavlink_worlds=0)


def _timed(fn, spent: list[float]):
    """``fn``, adding the seconds of each call to ``spent[0]``."""
    def timed(*a, **kw):
        t = time.perf_counter()
        try:
            return fn(*a, **kw)
        finally:
            spent[0] += time.perf_counter() - t
    return timed


def sb3_env(scale: float):
    env = gym.make("mavtwin/MixedFleet-v0", physical=K, delta=DELTA, backend="ideal")
    return gym.wrappers.TransformReward(env, lambda r: r * scale)


def sb3_return(model, sc) -> float:
    env = gym.make("mavtwin/MixedFleet-v0", physical_space=True, backend="ideal")
    obs, _ = env.reset(seed=0)
    total, trunc = 0.0, False
    while not trunc:
        a, _ = model.predict(obs, deterministic=True)
        obs, _, _, trunc, info = env.step(int(a))
        total += info["sum_rate"]
    return total


def batched_sb3_env(scale: float, n_envs: int):
    """SB3's VecEnv over mavtwin's batched worlds, the reward scaled as ``sb3_env``'s."""
    from mavtwin.envs.sb3_vec import MixedFleetSB3VecEnv
    from mavtwin.envs.vector import MixedFleetVectorEnv

    vec = MixedFleetVectorEnv(n_envs, physical=K, delta=DELTA, backend="ideal")
    return MixedFleetSB3VecEnv(gym.wrappers.vector.TransformReward(vec, lambda r: r * scale))


def run_sb3(steps: int, seed: int, n_envs: int, scale: float, sc, defaults: bool = False, batched: bool = False) -> tuple[float, float]:
    from stable_baselines3 import DQN
    from stable_baselines3.common.vec_env import DummyVecEnv

    env = batched_sb3_env(scale, n_envs) if batched else DummyVecEnv([lambda: sb3_env(scale)] * n_envs)
    if defaults:  # SB3's own defaults, as its users get them
        model = DQN("MlpPolicy", env, seed=seed, device="cpu", verbose=0)
    else:
        freq, grads = (64, 1) if n_envs == 1 else (1, 2 * n_envs // ENVS)
        model = DQN("MlpPolicy", env, learning_rate=5e-4, buffer_size=200_000, learning_starts=5_000, batch_size=256,
                    gamma=0.9, train_freq=freq, gradient_steps=grads, target_update_interval=32_000, exploration_fraction=0.3,
                    exploration_initial_eps=1.0, exploration_final_eps=0.02, max_grad_norm=10,
                    policy_kwargs={"net_arch": [256, 256]}, seed=seed, device="cpu", verbose=0)
    torch.set_num_threads(THREADS[0])
    grad_s = [0.0]
    model.train = _timed(model.train, grad_s)  # replay sampling and gradient steps: the work any agent at these settings does
    t0 = time.perf_counter()
    model.learn(total_timesteps=steps)
    total = time.perf_counter() - t0
    GRAD_SHARE.setdefault(n_envs, []).append(grad_s[0] / total)
    return steps / total, sb3_return(model, sc)


def run_ours(cfg: DQNConfig, key: str) -> tuple[float, float]:
    spent = [0.0]
    learn = Agent.learn
    Agent.learn = _timed(learn, spent)  # replay sampling and gradient steps, as SB3's model.train
    try:
        t0 = time.perf_counter()
        r = train(cfg, RunConfig(threads=THREADS[0]))
        total = time.perf_counter() - t0
    finally:
        Agent.learn = learn
    LEARN_S.setdefault(key, []).append(spent[0])
    return cfg.steps / total, r.physical_return


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--steps", type=int, default=200_000)
    ap.add_argument("--seeds", default="0,1,2")
    ap.add_argument("--hyper", choices=("matched", "sb3-defaults"), default="matched")
    ap.add_argument("--threads", type=int, default=1, help="torch threads, the same for every agent")
    args = ap.parse_args()
    THREADS[0] = args.threads
    sc = load("paper")
    bound = best_placement(sc).sum_rate
    seeds = [int(s) for s in args.seeds.split(",")]
    print(f"scenario: paper.toml; K={K} physical + {sc.uavs.count - K} virtual, delta={DELTA}, ideal backend; "
          f"{args.steps} transitions; seeds {seeds}; hyperparameters: {args.hyper}; {args.threads} torch thread(s) each")
    if args.hyper == "sb3-defaults":
        rows = {"mavtwin (SB3 defaults)": [], "SB3, 1 env": []}
    else:
        rows = {"mavtwin (matched)": [], "mavtwin (matched, bf16)": [], "SB3, 1 env": [], "SB3, 128 envs": [],
                "SB3, batched VecEnv": [], "mavtwin (tuned)": []}
    for seed in seeds:
        if args.hyper == "sb3-defaults":
            rows["mavtwin (SB3 defaults)"].append(run_ours(sb3_defaults(args.steps, seed), "mavtwin (SB3 defaults)"))
            rows["SB3, 1 env"].append(run_sb3(args.steps, seed, 1, 1.0 / bound, sc, defaults=True))
        else:
            rows["mavtwin (matched)"].append(run_ours(matched(args.steps, seed), "mavtwin (matched)"))
            rows["mavtwin (matched, bf16)"].append(run_ours(replace(matched(args.steps, seed), precision="bf16"), "mavtwin (matched, bf16)"))
            rows["SB3, 1 env"].append(run_sb3(args.steps, seed, 1, 1.0 / bound, sc))
            rows["SB3, 128 envs"].append(run_sb3(args.steps, seed, ENVS, 1.0 / bound, sc))
            rows["SB3, batched VecEnv"].append(run_sb3(args.steps, seed, ENVS, 1.0 / bound, sc, batched=True))
            rows["mavtwin (tuned)"].append(run_ours(DQNConfig(physical=K, delta=DELTA, seed=seed, steps=args.steps, n_envs=ENVS, mavlink_worlds=0),
                                                     "mavtwin (tuned)"))
        print(f"seed {seed}: " + "; ".join(f"{k} {v[-1][0]:.0f}/s {100 * v[-1][1] / (50 * bound):.2f} %" for k, v in rows.items()), flush=True)
    base = statistics.median(s for s, _ in rows["SB3, 1 env"])
    print(f"{'agent':<25}{'steps/s':>10}{'x SB3 1 env':>13}{'return % of bound':>19}")
    for k, v in rows.items():
        sps = statistics.median(s for s, _ in v)
        share = statistics.median(100 * r / (50 * bound) for _, r in v)
        print(f"{k:<25}{sps:>10.0f}{sps / base:>13.1f}{share:>19.2f}")
    if GRAD_SHARE.get(1):
        print(f"SB3 1 env spent {100 * statistics.median(GRAD_SHARE[1]):.1f} % of its run in training calls (replay sampling, gradient steps)")
    sb3_s = args.steps / base
    for k, spent in LEARN_S.items():
        s = statistics.median(spent)
        print(f"{k} spent {s:.1f} s in Agent.learn (replay sampling, gradient steps): with env and acting free it would be "
              f"at most {sb3_s / s:.1f}x SB3 1 env (the ceiling at its own gradient speed)")


if __name__ == "__main__":
    main()
