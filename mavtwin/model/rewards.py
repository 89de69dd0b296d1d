"""Slot rewards of a mixed fleet: noiseless (physical space) and as the twin sees them.

Vectorised over a batch of environments: positions (E, M, 2), one noise stream per env.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from mavtwin.model import channel, noise
from mavtwin.model.scenario import Scenario


@dataclass(frozen=True)
class SlotRewards:
    train: np.ndarray
    """(E,) the twin's sum rate: noisy where UAVs are virtual (the training reward)."""
    sum_rate: np.ndarray
    """(E,) the noiseless sum rate: what the physical space would give."""
    per_uav: np.ndarray
    """(E, M) rate each UAV delivers to the users it serves (noiseless)."""


def slot_rewards(
    xy: np.ndarray,
    users: np.ndarray,
    sc: Scenario,
    virtual: np.ndarray,
    delta: float,
    noise_model: str,
    keys: np.ndarray,
    counters: np.ndarray,
) -> SlotRewards:
    """``virtual`` is an (M,) bool mask; noise for env e is drawn from (keys[e], counters[e])."""
    ch, h = sc.channel, sc.uavs.height_m
    l2 = channel.distance_sq(xy, users, h)  # (E, N, M)
    best = l2.argmin(axis=-1)
    served = channel.rate_from_dist_sq(np.take_along_axis(l2, best[..., None], -1)[..., 0], ch)  # (E, N)
    total = served.sum(axis=-1)
    m = xy.shape[-2]
    per_uav = np.stack([(served * (best == j)).sum(-1) for j in range(m)], axis=-1)
    n_virtual = int(virtual.sum())
    if n_virtual == 0 or delta == 0.0:
        train = total
    elif noise_model == "reward":
        train = channel.noisy_reward(total, n_virtual, delta, noise.standard_normal(keys, counters, 1)[:, 0])
    else:
        e, n = served.shape
        z = noise.standard_normal(keys, counters, n * n_virtual).reshape(e, n, n_virtual)
        r_virtual = channel.noisy_per_pair(channel.rate_from_dist_sq(l2[..., virtual], ch), delta, z)
        best_virtual = r_virtual.max(axis=-1)
        if n_virtual < m:
            l2p = l2[..., ~virtual].min(axis=-1)
            train = np.maximum(best_virtual, channel.rate_from_dist_sq(l2p, ch)).sum(-1)
        else:
            train = best_virtual.sum(-1)
    return SlotRewards(train, total, per_uav)
