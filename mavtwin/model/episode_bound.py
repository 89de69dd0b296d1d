"""The most any policy can earn in an episode: a proven upper bound on the noiseless return.

The static bound assumes every slot is spent at the best placement, but every UAV starts at
the hangar and moves one step a slot. So after t moves a UAV can only be at the positions
``reach(t)`` lists: the positions that some t headings lead to, found by applying the
env's own move rule (``motion.move``, clipping included) to every position after t - 1
moves. Slot t's sum rate is then at most the best placement of the M UAVs over those
positions. The bound adds up that per-slot maximum.

Each per-slot maximum is bounded by Lagrangian duality, so the bound is proven and not
merely found by a search. The slot's sum rate is a facility-location objective,
``sum_n max_j r(n, p_j)``. Price each user n at ``u_n >= 0``. For any placement,
``sum_n max_j r_nj <= sum_n u_n + sum_j s(p_j)``, where ``s(p) = sum_n max(0, r_np - u_n)``.
The right side is at most ``sum_n u_n`` plus the M largest scores over distinct positions.
Any ``u`` gives a bound, and subgradient steps on ``u`` tighten it. A local search over
placements gives the lower side: where the two meet, the per-slot maximum is exact. On the
shipped layouts they meet to within 1e-4 of the bound.

What it leaves out: the path. Slot t and slot t + 1 may use placements that no one move
joins. The measured cost of that relaxation is small (docs/learning.md).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

from mavtwin.model import channel, motion
from mavtwin.model.disk_cache import disk_cached
from mavtwin.model.scenario import Scenario

_TOL = 1e-9


@dataclass(frozen=True)
class EpisodeBound:
    upper: float
    """Upper bound on the noiseless episode return of every policy."""
    per_slot: tuple[float, ...]
    """Slot t's bound (t = 1..T): the best placement over ``reach(t)``."""
    per_slot_found: tuple[float, ...]
    """The best placement the local search found at each slot (lower side of ``per_slot``)."""

    @property
    def gap(self) -> float:
        """Sum over slots of bound less found: 0 when every per-slot maximum is exact."""
        return float(sum(self.per_slot) - sum(self.per_slot_found))


def reach(sc: Scenario, slots: int) -> list[np.ndarray]:
    """Positions (P_t, 2) one UAV can occupy after exactly t = 1..slots moves from the hangar,
    by the env's move rule (a move into a wall is clipped, so the UAV stays)."""
    cur = sc.hangar[None]
    out = []
    for _ in range(slots):
        nxt = motion.move(np.repeat(cur, motion.HEADINGS, axis=0), np.tile(np.arange(motion.HEADINGS), len(cur)), sc.step_m, sc.size_m)
        cur = np.unique(nxt, axis=0)  # exact floats: positions are sums of the same steps
        out.append(cur)
    return out


def _top(scores: np.ndarray, m: int) -> np.ndarray:
    """Indices of the m largest scores (all of them if fewer)."""
    if len(scores) <= m:
        return np.arange(len(scores))
    return np.argpartition(-scores, m - 1)[:m]


def _local_search(r: np.ndarray, m: int, starts: int = 4) -> tuple[float, np.ndarray]:
    """A good placement of m UAVs over the columns of r (N, P): greedy, then best single moves."""
    best_val, best_sel = -np.inf, None
    rng = np.random.default_rng(0)
    for start in range(starts):
        if start:
            sel = list(rng.choice(r.shape[1], m, replace=r.shape[1] < m))
        else:  # greedy first
            sel, cover = [], np.zeros(r.shape[0])
            for _ in range(m):
                j = int(np.maximum(cover[:, None], r).sum(0).argmax())
                sel.append(j)
                cover = np.maximum(cover, r[:, j])
        cur = r[:, sel].max(1).sum()
        improved = True
        while improved:
            improved = False
            for j in range(m):
                others = r[:, sel[:j] + sel[j + 1:]].max(1) if m > 1 else np.zeros(r.shape[0])
                vals = np.maximum(others[:, None], r).sum(0)
                p = int(vals.argmax())
                if vals[p] > cur * (1 + 1e-12):
                    sel[j], cur, improved = p, vals[p], True
        if cur > best_val:
            best_val, best_sel = cur, np.array(sel)
    return float(best_val), best_sel


def slot_bound(r: np.ndarray, m: int, iters: int = 3000) -> tuple[float, float]:
    """(upper, found): a Lagrangian upper bound on ``max over m columns of sum_n max r``, r (N, P),
    and the best value the local search found."""
    found, sel = _local_search(r, m)
    u = r[:, sel].max(1)  # prices from the found placement: the bound starts near it
    upper = np.inf
    for k in range(iters):
        s = np.maximum(0.0, r - u[:, None]).sum(0)
        top = _top(s, m)
        value = u.sum() + s[top].sum()
        upper = min(upper, value)
        if upper - found <= _TOL * found:
            break
        g = 1.0 - (r[:, top] > u[:, None]).sum(1)
        norm = float((g * g).sum())
        if norm == 0.0:
            break
        u = np.maximum(0.0, u - (value - found) / norm / np.sqrt(1.0 + k / 100.0) * g)
    return float(upper), found


@functools.lru_cache(maxsize=64)
@disk_cached
def episode_bound(sc: Scenario) -> EpisodeBound:
    """The episode upper bound for ``sc`` on the twin's model (cached: a frozen scenario, a few
    seconds each)."""
    users, h, ch = sc.user_xy(), sc.uavs.height_m, sc.channel
    return episode_bound_on(sc, lambda pts: channel.rates(pts, users, h, ch))


def episode_bound_on(sc: Scenario, rates) -> EpisodeBound:
    """The same bound for any rate model: ``rates(pts)`` gives (N, P) for positions (P, 2) (an
    oracle passes the true world's; the duality holds for any rates)."""
    m = sc.uavs.count
    upper, found, seen = [], [], {}
    for pts in reach(sc, sc.episode.slots):
        key = pts.tobytes()
        if key not in seen:  # past the far corner the set repeats every other slot
            seen[key] = slot_bound(rates(pts), m)  # (N, P): each position as a UAV
        upper.append(seen[key][0])
        found.append(seen[key][1])
    return EpisodeBound(float(sum(upper)), tuple(upper), tuple(found))
