"""Model-based baselines: the static-placement upper bound and the fly-to-placement heuristic.

With users fixed, a slot's sum rate depends only on where the UAVs are, so its maximum over
placements bounds every slot of every policy. The optimiser is multi-start gradient ascent
on a smooth max (log-sum-exp), from k-means placements; the exact objective picks the best.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np
import torch

from mavtwin.model import channel, mobility, motion
from mavtwin.model.disk_cache import disk_cached
from mavtwin.model.scenario import Scenario


@dataclass(frozen=True)
class Placement:
    xy: np.ndarray
    """(M, 2) UAV positions, metres."""
    sum_rate: float
    """Per-slot sum rate there: the static upper bound."""


def _kmeans(users: np.ndarray, m: int, rng: np.random.Generator, iters: int = 50) -> np.ndarray:
    c = users[rng.choice(len(users), m, replace=False)].copy()
    for _ in range(iters):
        lab = ((users[:, None] - c[None]) ** 2).sum(-1).argmin(1)
        c = np.array([users[lab == j].mean(0) if (lab == j).any() else c[j] for j in range(m)])
    return c


@functools.lru_cache(maxsize=64)
@disk_cached
def best_placement(sc: Scenario, restarts: int = 16, steps: int = 300, seed: int = 0) -> Placement:
    """Deterministic in its arguments (a frozen scenario), so cached: sweeps, the trainer and
    the report ask for the same bound many times, and each ask costs ~1-2 s."""
    users = sc.user_xy()
    m, h, ch = sc.uavs.count, sc.uavs.height_m, sc.channel
    rng = np.random.default_rng(seed)
    inits = np.stack([_kmeans(users, m, rng) for _ in range(restarts)])
    p = torch.tensor(inits, dtype=torch.float64, requires_grad=True)
    u = torch.tensor(users)
    opt = torch.optim.Adam([p], lr=1.0)
    snr, l0sq, half_theta = ch.snr_at_l0, ch.l0_m**2, ch.theta / 2
    size = torch.tensor(sc.size_m, dtype=torch.float64)
    for i in range(steps):
        sharp = 2.0 + 20.0 * i / steps  # anneal the smooth max toward the true max
        l2 = ((u[None, :, None, :] - p[:, None, :, :]) ** 2).sum(-1) + h * h
        r = torch.log2(1 + snr * (l0sq / l2) ** half_theta)
        obj = (torch.logsumexp(sharp * r, dim=-1) / sharp).sum()
        opt.zero_grad()
        (-obj).backward()
        opt.step()
        with torch.no_grad():
            p.clamp_(min=torch.zeros(2, dtype=torch.float64), max=size)
    cand = p.detach().numpy()
    scores = channel.sum_rate_noiseless(cand, users, h, ch)
    best = int(np.argmax(scores))
    xy = cand[best].copy()
    xy.setflags(write=False)  # the cached result is shared
    return Placement(xy, float(scores[best]))


def table_placement(table: np.ndarray, cand_xy: np.ndarray, m: int, starts: np.ndarray) -> Placement:
    """The best placement of M UAVs among candidate positions (C, 2) whose rates to the N
    users are ``table`` (C, N): coordinate ascent (each UAV in turn to its best candidate
    given the others') from each start (S, M) of candidate indices, until no UAV moves. For a
    rate model known only as numbers (an oracle's true world), where ``best_placement``'s
    gradient has nothing to follow."""
    best_val, best_pick = -np.inf, None
    for pick in np.asarray(starts):
        pick = pick.copy()
        while True:
            moved = False
            for j in range(m):
                others = np.delete(table[pick], j, axis=0).max(0) if m > 1 else np.zeros(table.shape[1])
                c = int(np.maximum(table, others).sum(1).argmax())
                if c != pick[j] and np.maximum(table[c], others).sum() > np.maximum(table[pick[j]], others).sum() + 1e-9:
                    pick[j], moved = c, True
            if not moved:
                break
        val = float(table[pick].max(0).sum())
        if val > best_val:
            best_val, best_pick = val, pick
    xy = cand_xy[best_pick].copy()
    xy.setflags(write=False)
    return Placement(xy, best_val)


def assign_targets(start: np.ndarray, targets: np.ndarray) -> np.ndarray:
    """Target index for each UAV: the assignment minimising total distance. Exhaustive up to
    M = 8; past that, greedy by nearest pair, which is still exact when every UAV starts at
    one point (the hangar), since then every assignment costs the same."""
    from itertools import permutations

    m = len(start)
    if m > 8:
        d = np.linalg.norm(start[:, None] - targets[None], axis=-1)
        out = np.full(m, -1)
        for _ in range(m):
            i, j = np.unravel_index(np.argmin(d), d.shape)
            out[i] = j
            d[i, :], d[:, j] = np.inf, np.inf
        return out
    best, best_cost = None, np.inf
    for perm in permutations(range(m)):
        cost = np.linalg.norm(start - targets[list(perm)], axis=1).sum()
        if cost < best_cost:
            best, best_cost = perm, cost
    return np.array(best)


def heading_toward(xy: np.ndarray, target: np.ndarray) -> np.ndarray:
    """Heading per UAV that most reduces its distance to its target (largest-error axis)."""
    d = target - xy
    along_x = np.abs(d[..., 0]) >= np.abs(d[..., 1])
    hx = np.where(d[..., 0] >= 0, motion.EAST, motion.WEST)
    hy = np.where(d[..., 1] >= 0, motion.NORTH, motion.SOUTH)
    return np.where(along_x, hx, hy)


def episode_return(sc: Scenario, policy, judge=None) -> float:
    """Noiseless return of ``policy.headings(xy, slots_left)`` over one episode from the hangar,
    judged by ``judge(xy)`` -> rates (N, M) (default: the twin's model; an oracle passes the
    true world's, so a policy planned on the model is scored where it really flies). Moving
    users are judged where each slot ends in the physical space's episode (``mobility.JUDGED_EPISODE``)."""
    xy = sc.hangar_tiles()
    total = 0.0
    for t in range(sc.episode.slots):
        xy = motion.move(xy, policy.headings(xy, sc.episode.slots - t), sc.step_m, sc.size_m)
        if judge is None:
            total += float(channel.sum_rate_noiseless(xy, mobility.users_at(sc, mobility.JUDGED_EPISODE, t + 1), sc.uavs.height_m,
                                                      sc.channel))
        else:
            total += float(channel.sum_rate(judge(xy)))
    return total


def random_returns(sc: Scenario, episodes: int = 200, seed: int = 0, judge=None) -> np.ndarray:
    """Noiseless return of uniformly random headings, one per episode, judged by ``judge(xy)``
    -> rates (E, N, M) for UAVs at (E, M, 2) (default: the twin's model; an oracle passes the
    true world's)."""
    rng = np.random.default_rng(seed)
    xy = sc.hangar_tiles(episodes)
    total = np.zeros(episodes)
    for t in range(sc.episode.slots):
        xy = motion.move(xy, rng.integers(0, motion.HEADINGS, (episodes, sc.uavs.count)), sc.step_m, sc.size_m)
        users = mobility.users_at(sc, mobility.JUDGED_EPISODE, t + 1)  # (moving users: as episode_return judges)
        total += channel.sum_rate_noiseless(xy, users, sc.uavs.height_m, sc.channel) if judge is None else channel.sum_rate(judge(xy))
    return total


def random_return(sc: Scenario, episodes: int = 200, seed: int = 0) -> float:
    """Mean noiseless return of uniformly random headings over ``episodes`` episodes."""
    return float(random_returns(sc, episodes, seed).mean())


def heuristic_return(sc: Scenario, placement: Placement | None = None) -> float:
    """Noiseless episode return of the fly-to-placement heuristic from the hangar."""
    return episode_return(sc, FlyToPlacement(sc, placement))


class FlyToPlacement:
    """Heuristic policy: fly each UAV straight to its slot of the optimised placement."""

    def __init__(self, sc: Scenario, placement: Placement | None = None) -> None:
        self.sc = sc
        self.placement = placement or best_placement(sc)
        hangar = sc.hangar_tiles()
        self.targets = self.placement.xy[assign_targets(hangar, self.placement.xy)]

    def headings(self, xy: np.ndarray, slots_left: int = 0) -> np.ndarray:
        """Heading per UAV for positions (..., M, 2) in metres (the slots left do not matter)."""
        return heading_toward(xy, self.targets)
