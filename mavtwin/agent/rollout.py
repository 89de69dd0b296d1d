"""The one greedy rollout: a Q-network flies whole episodes of any batched env.

The env is anything with ``reset(seeds)`` and ``step(headings)`` returning a ``BatchedStep``:
the in-process core (snapshot selection, the physical-space score) or the MAVLink worlds
(``mavtwin evaluate``).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import torch

from mavtwin.agent.qnet import QNet
from mavtwin.envs.physical_space import PhysicalSpace


@dataclass
class Rollout:
    train: float
    """Mean over the envs of the twin-reward return (noisy where UAVs are virtual)."""
    physical: float
    """Mean noiseless (physical-space) return of the scenario's objective (the sum rate's,
    under the paper's reward)."""
    track_obs: list[np.ndarray] = field(default_factory=list)
    """With ``track``: the observation at the start and after each slot, (E, 2M) each."""


def rollout(qnet: QNet, env, seeds, track: bool = False) -> Rollout:
    obs = env.reset(seeds)
    n = len(obs)
    train, phys = np.zeros(n), np.zeros(n)
    out = Rollout(0.0, 0.0, [obs] if track else [])
    for _ in range(env.sc.episode.slots):
        with torch.no_grad():
            heads = qnet.greedy(torch.as_tensor(obs)).numpy()
        step = env.step(heads)
        train += step.reward
        phys += step.objective
        if track:
            out.track_obs.append(step.final_obs)
        obs = step.obs
    out.train, out.physical = float(train.mean()), float(phys.mean())
    return out


def physical_return(qnet: QNet, space: PhysicalSpace, episodes: int = 1) -> float:
    """Mean return of the greedy policy in the physical space (in-process, noiseless)."""
    return rollout(qnet, space.worlds(episodes), np.arange(episodes)).physical
