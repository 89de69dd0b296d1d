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
    marginal: np.ndarray | None = None
    """(E, M) each UAV's marginal gain in the twin's view: ``train`` less what it would be
    without that UAV (its users fall back to their next best UAV). Only when asked for."""
    served: np.ndarray | None = None
    """(E, N) each user's rate from its best UAV, noiseless: ``sum_rate`` user by user."""
    train_users: np.ndarray | None = None
    """(E, N) the same as the twin sees it (noisy where UAVs are virtual): ``train`` user by
    user. None under the "reward" noise model, whose noise is on the sum alone."""


def marginal_gains(r: np.ndarray) -> np.ndarray:
    """Rates (E, N, M) as the twin sees them -> (E, M): what each UAV adds to the sum of the
    users' best rates. A user adds its best rate less its second best to its best UAV and
    nothing to the others; with one UAV, the whole of its rate. Sums to at most the sum rate."""
    m = r.shape[-1]
    if m == 1:
        return r.sum(-2)
    top2 = np.partition(r, m - 2, axis=-1)[..., m - 2:]  # (E, N, 2): second best, best
    gain = top2[..., 1] - top2[..., 0]
    best = r.argmax(-1)
    # a mask per UAV, not channel.sum_by_uav: its summation order is the one the measured
    # marginal-credit runs were trained with, so they stay reproducible to the bit
    return np.stack([(gain * (best == j)).sum(-1) for j in range(m)], axis=-1)


def slot_rewards(
    xy: np.ndarray,
    users: np.ndarray,
    sc: Scenario,
    virtual: np.ndarray,
    delta: float,
    noise_model: str,
    keys: np.ndarray,
    counters: np.ndarray,
    marginal: bool = False,
    model_users: np.ndarray | None = None,
) -> SlotRewards:
    """``virtual`` is an (M,) bool mask; noise for env e is drawn from (keys[e], counters[e]).
    ``marginal`` adds each UAV's marginal gain (per-pair noise model only: the reward model's
    noise is on the sum alone, so it says nothing of who earned it). ``model_users``: where
    the twin believes the users are, if not at ``users`` (moving users it knows only from the
    episode's start): its virtual UAVs rate them there; the noiseless figures stay the truth's."""
    ch, h = sc.channel, sc.uavs.height_m
    l2 = channel.distance_sq_by_uav(xy, users, h)  # (E, M, N): reductions over M run along rows
    best, nearest = channel.nearest_uav(l2)
    served = channel.rate_from_dist_sq(nearest, ch)  # (E, N)
    total = served.sum(axis=-1)
    m = xy.shape[-2]
    per_uav = channel.sum_by_uav(served, best, m)
    n_virtual = int(virtual.sum())
    seen = l2  # the twin's view of the distances: the virtual UAVs' to where it believes the users are
    if model_users is not None and n_virtual:
        seen = l2.copy()
        seen[..., virtual, :] = channel.distance_sq_by_uav(xy[..., virtual, :], model_users, h)
    if marginal:
        if noise_model != "per_pair" and n_virtual and delta:
            raise ValueError("marginal gains need the per-pair noise model")
        return _with_marginal(np.ascontiguousarray(seen.swapaxes(-1, -2)), served, per_uav, sc, virtual, delta, keys, counters)
    users_train = None
    if seen is not l2:  # the twin's noiseless view differs from the truth's: per pair, even at delta 0
        std = _pair_draws(keys, counters, served.shape[-1], n_virtual).swapaxes(-1, -2)
        view = channel.rate_from_dist_sq(seen, ch)
        view[..., virtual, :] = channel.noisy_per_pair(view[..., virtual, :], delta, std)
        users_train = view.max(axis=-2)
        return SlotRewards(users_train.sum(-1), total, per_uav, served=served, train_users=users_train)
    if n_virtual == 0 or delta == 0.0:
        train, users_train = total, served
    elif noise_model == "reward":
        train = channel.noisy_reward(total, n_virtual, delta, noise.standard_normal(keys, counters, 1)[:, 0])
    else:
        # (E, V, N) rates, each pair given the draw it has in the user-major (E, N, V) order
        std = _pair_draws(keys, counters, served.shape[-1], n_virtual).swapaxes(-1, -2)
        best_virtual = channel.noisy_per_pair(channel.rate_from_dist_sq(l2[..., virtual, :], ch), delta, std).max(axis=-2)
        if n_virtual < m:
            l2p = l2[..., ~virtual, :].min(axis=-2)
            users_train = np.maximum(best_virtual, channel.rate_from_dist_sq(l2p, ch))
        else:
            users_train = best_virtual
        train = users_train.sum(-1)
    return SlotRewards(train, total, per_uav, served=served, train_users=users_train)


def _pair_draws(keys: np.ndarray, counters: np.ndarray, n: int, v: int) -> np.ndarray:
    """Eq.2's draws, (E, N, V): one per (user, virtual UAV) pair from each env's stream, in
    that order whatever layout the rates are in."""
    return noise.standard_normal(keys, counters, n * v).reshape(len(keys), n, v)


def _with_marginal(l2, served, per_uav, sc, virtual, delta, keys, counters) -> SlotRewards:
    """The per-pair twin view as one (E, N, M) matrix: the same noise draws, so the same
    ``train`` as the branch above, and the marginal gains from it."""
    r = channel.rate_from_dist_sq(l2, sc.channel)
    if virtual.any() and delta:
        r[..., virtual] = channel.noisy_per_pair(r[..., virtual], delta, _pair_draws(keys, counters, r.shape[-2], int(virtual.sum())))
    best = r.max(-1)
    return SlotRewards(best.sum(-1), served.sum(-1), per_uav, marginal_gains(r), served=served, train_users=best)


def measured_rewards(
    xy: np.ndarray,
    users: np.ndarray,
    height_m: float,
    model,
    phys_rates: np.ndarray,
    delta: float,
    noise_model: str,
    keys: np.ndarray,
    counters: np.ndarray,
    marginal: bool = False,
) -> SlotRewards:
    """Rewards where the physical UAVs' rates were measured (``physical_rates = "reported"``):
    ``phys_rates`` (E, K, N) are the first K UAVs' rates as reported, UAV-major; the virtual
    UAVs' come from the twin's ``model`` (``calibration.TwinChannel``) with its noise, drawn
    exactly as ``slot_rewards`` draws it. ``sum_rate`` is the twin's noiseless view: measured
    where it measured, its model elsewhere. Reductions over the UAVs run along rows of N users
    (as in ``slot_rewards``)."""
    k, m = phys_rates.shape[-2], xy.shape[-2]
    r = np.empty((*xy.shape[:-2], m, len(users)))
    r[..., :k, :] = phys_rates
    if k < m:
        r[..., k:, :] = model.rates_by_uav(xy[..., k:, :], users, height_m)
    best, low = channel.nearest_uav(-r)  # the best rate is the nearest in -r
    served = -low
    total = served.sum(-1)
    per_uav = channel.sum_by_uav(served, best, m)
    v = m - k
    if v == 0 or delta == 0.0:
        return SlotRewards(total, total, per_uav, marginal_gains(np.swapaxes(r, -1, -2)) if marginal else None, served, served)
    if noise_model == "reward":
        if marginal:
            raise ValueError("marginal gains need the per-pair noise model")
        return SlotRewards(channel.noisy_reward(total, v, delta, noise.standard_normal(keys, counters, 1)[:, 0]), total, per_uav,
                           served=served)
    # (E, V, N) rates, each pair given the draw it has in the user-major (E, N, V) order
    noisy = channel.noisy_per_pair(r[..., k:, :], delta, _pair_draws(keys, counters, r.shape[-1], v).swapaxes(-1, -2))
    if marginal:
        full = np.swapaxes(np.concatenate([r[..., :k, :], noisy], -2), -1, -2)  # (E, N, M), as marginal_gains takes it
        best = full.max(-1)
        return SlotRewards(best.sum(-1), total, per_uav, marginal_gains(full), served, best)
    best_virtual = noisy.max(axis=-2)
    train = np.maximum(best_virtual, r[..., :k, :].max(axis=-2)) if k else best_virtual
    return SlotRewards(train.sum(-1), total, per_uav, served=served, train_users=train)
