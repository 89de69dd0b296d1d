"""Greedy rollouts of a Q-network over the in-process mixed fleet, and the replay warm start."""

from __future__ import annotations

import numpy as np
import torch

from .. import motion
from ..batched_env import BatchedMixedFleet
from .qnet import QNet
from .replay import Replay


def rollout(qnet: QNet, env: BatchedMixedFleet, seeds) -> tuple[float, float]:
    """Greedy episode(s) in ``env``: mean (twin reward return, noiseless return)."""
    obs = env.reset(seeds)
    train, phys = np.zeros(env.n_envs), np.zeros(env.n_envs)
    for _ in range(env.sc.episode.slots):
        with torch.no_grad():
            heads = qnet.greedy(torch.as_tensor(obs)).numpy()
        out = env.step(motion.encode(heads))
        train += out.reward
        phys += out.sum_rate
        obs = out.obs
    return float(train.mean()), float(phys.mean())


def evaluate(qnet: QNet, sc, episodes: int = 1) -> float:
    """Mean return of the greedy policy in the physical space (in-process, noiseless)."""
    return rollout(qnet, BatchedMixedFleet(sc, episodes, physical=sc.uavs.count, delta=0.0), np.arange(episodes))[1]


def warm_start(replay: Replay, path, sc, scale: float, gamma: float) -> int:
    from ..tlog.slots import load_transitions

    tr = load_transitions(path, sc)
    n = len(tr["obs"])
    if n:
        replay.add(torch.as_tensor(tr["obs"]), torch.as_tensor(tr["heads"]), torch.as_tensor(tr["reward"] * scale),
                   torch.as_tensor(tr["next_obs"]), torch.full((n,), gamma))
    return n
