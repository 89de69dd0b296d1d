"""A CleanRL-style DQN, one file, over mavtwin's Gymnasium vector env.

N worlds step in one call (``gym.make_vec``), the replay is a numpy ring, and the episode
end is a truncation (a time limit), so its target bootstraps from ``info["final_obs"]``
(the vector env's SAME_STEP autoreset puts the finished episode's last observation there).
At the end the greedy policy flies one episode of the same scenario with every UAV
physical and noiseless (``physical_space=True``, in-process), and its return is printed.

    .venv/bin/python docs/examples/cleanrl_dqn.py --total-timesteps 200000 --num-envs 64
"""

import argparse
import time

import gymnasium as gym
import numpy as np
import torch
import torch.nn as nn

import mavtwin  # noqa: F401  (registers mavtwin/MixedFleet-v0 and its vector entry point)


def parse_args():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--total-timesteps", type=int, default=200_000, help="transitions, all worlds together (default 200000)")
    p.add_argument("--num-envs", type=int, default=64, help="worlds stepped in one call (default 64)")
    p.add_argument("--physical", type=int, default=2, help="physical UAVs per world, in-process here (default 2)")
    p.add_argument("--delta", type=float, default=0.8, help="the twin's noise variance on the virtual UAVs (default 0.8)")
    p.add_argument("--seed", type=int, default=0, help="seed of the worlds, the network and exploration (default 0)")
    p.add_argument("--learning-starts", type=int, default=5_000, help="transitions before the first update (default 5000)")
    return p.parse_args()


class QNetwork(nn.Module):
    def __init__(self, obs_dim: int, n_actions: int):
        super().__init__()
        self.net = nn.Sequential(nn.Linear(obs_dim, 256), nn.ReLU(), nn.Linear(256, 256), nn.ReLU(), nn.Linear(256, n_actions))

    def forward(self, x):
        return self.net(x)


def main():
    args = parse_args()
    torch.manual_seed(args.seed)
    rng = np.random.default_rng(args.seed)
    envs = gym.make_vec("mavtwin/MixedFleet-v0", num_envs=args.num_envs, vectorization_mode="vector_entry_point",
                        physical=args.physical, delta=args.delta, backend="ideal")
    n_actions, obs_dim = int(envs.single_action_space.n), envs.single_observation_space.shape[0]
    q, target = QNetwork(obs_dim, n_actions), QNetwork(obs_dim, n_actions)
    target.load_state_dict(q.state_dict())
    opt = torch.optim.Adam(q.parameters(), lr=5e-4)
    scale = 1.0 / 2112.0  # about the static bound per slot: rewards near 1
    size = 200_000
    buf_o, buf_n = np.zeros((size, obs_dim), np.float32), np.zeros((size, obs_dim), np.float32)
    buf_a, buf_r = np.zeros(size, np.int64), np.zeros(size, np.float32)
    filled, ptr = 0, 0

    obs, _ = envs.reset(seed=args.seed)
    steps, t0, returns, ep = 0, time.perf_counter(), [], np.zeros(args.num_envs)
    while steps < args.total_timesteps:
        eps = max(0.02, 1.0 - steps / (0.3 * args.total_timesteps))
        with torch.no_grad():
            greedy = q(torch.as_tensor(obs)).argmax(1).numpy()
        actions = np.where(rng.random(args.num_envs) < eps, rng.integers(0, n_actions, args.num_envs), greedy)
        next_obs, rewards, terminated, truncated, infos = envs.step(actions)
        real_next = next_obs.copy()
        for i in np.flatnonzero(truncated):  # SAME_STEP autoreset: the episode's last observation
            real_next[i] = infos["final_obs"][i]
        idx = (ptr + np.arange(args.num_envs)) % size
        buf_o[idx], buf_n[idx], buf_a[idx], buf_r[idx] = obs, real_next, actions, rewards * scale
        ptr, filled = (ptr + args.num_envs) % size, min(size, filled + args.num_envs)
        ep += rewards
        if truncated.any():
            returns.append(float(ep[truncated].mean()))
            ep[truncated] = 0.0
        obs, steps = next_obs, steps + args.num_envs
        if steps > args.learning_starts:
            for _ in range(2):
                b = rng.integers(0, filled, 256)
                with torch.no_grad():  # a time limit is no terminal state: always bootstrap
                    y = torch.as_tensor(buf_r[b]) + 0.9 * target(torch.as_tensor(buf_n[b])).max(1).values
                pred = q(torch.as_tensor(buf_o[b])).gather(1, torch.as_tensor(buf_a[b])[:, None]).squeeze(1)
                loss = nn.functional.smooth_l1_loss(pred, y)
                opt.zero_grad()
                loss.backward()
                nn.utils.clip_grad_norm_(q.parameters(), 10.0)
                opt.step()
            if (steps // args.num_envs) % 250 == 0:
                target.load_state_dict(q.state_dict())
    envs.close()
    wall = time.perf_counter() - t0
    print(f"{steps} transitions in {wall:.1f} s ({steps / wall:,.0f}/s); last training episodes' return {np.mean(returns[-4:]):.1f}")

    judge = gym.make("mavtwin/MixedFleet-v0", physical_space=True, backend="ideal")  # every UAV real, no noise
    o, _ = judge.reset(seed=args.seed)
    total, done = 0.0, False
    while not done:
        with torch.no_grad():
            a = int(q(torch.as_tensor(o)[None]).argmax(1))
        o, r, term, trunc, _ = judge.step(a)
        total, done = total + r, term or trunc
    judge.close()
    print(f"greedy return in the physical space: {total:.1f} bit/s/Hz over the episode")


if __name__ == "__main__":
    main()
