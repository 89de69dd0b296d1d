"""The paper's question for any price: below what price of a physical UAV-slot would G
choose each K? Pure.

A physical UAV-slot's price is its measured sync traffic and energy at the scenario's
weights, scaled by one factor f (f = 1: the price measured). With K physical UAVs a run
flies K T UAV-slots (T transitions), so, with the best measured δ at each K,

    U_K(p) = a_K - K T p,   a_K = eta R_K - alpha e^(beta delta_K) - zeta K

is a line in the price p, and G's choice at p is the K whose line is highest. K wins on
the interval [lo_K, hi_K) of prices, where for every j > K, a_K - K T p >= a_j - j T p gives
the lower end and every j < K the upper; an empty interval: K is never the best. Each K's
tie with the best all-virtual twin, (a_K - a_0) / (K T), is given with a 95 % interval
from a bootstrap over the seeds (a seed's runs stay together).
"""

from __future__ import annotations

import math

import numpy as np


def chosen_ranges(a: dict[int, float], transitions: int) -> dict[int, tuple[float, float]]:
    """K -> [lo, hi) of prices per UAV-slot at which K has the highest U (lo >= hi: never)."""
    out = {}
    for k, ak in a.items():
        lo = max([0.0] + [(a[j] - ak) / ((j - k) * transitions) for j in a if j > k])
        hi = min([math.inf] + [(ak - a[j]) / ((k - j) * transitions) for j in a if j < k])
        out[k] = (lo, hi)
    return out


def choice_at(a: dict[int, float], transitions: int, price: float) -> int:
    """G's K at ``price`` per UAV-slot (ties to the fewer physical UAVs)."""
    return max(sorted(a), key=lambda k: (a[k] - k * transitions * price, -k))


def tie_price(a: np.ndarray, a_virtual: np.ndarray, uav_slots: float, n_boot: int = 2000, rng_seed: int = 0) -> tuple:
    """(price, lo, hi): the price per physical UAV-slot below which a point that flies
    ``uav_slots`` beats all-virtual, from per-seed ``a`` (same seed order), with its 95 %
    bootstrap interval over the seeds."""
    diff = (np.asarray(a, dtype=float) - np.asarray(a_virtual, dtype=float)) / uav_slots
    picks = np.random.default_rng(rng_seed).integers(0, len(diff), (n_boot, len(diff)))
    lo, hi = np.quantile(diff[picks].mean(axis=1), [0.025, 0.975])
    return float(diff.mean()), float(lo), float(hi)


def tie_with_virtual(a_seeds: dict[int, np.ndarray], transitions: int, n_boot: int = 2000, rng_seed: int = 0) -> dict:
    """K >= 1 -> (price, lo, hi): the price per UAV-slot below which K beats all-virtual (K = 0),
    and its 95 % bootstrap interval over seeds; ``a_seeds`` K -> per-seed a_K (same seed order)."""
    return {k: tie_price(ak, a_seeds[0], k * transitions, n_boot, rng_seed) for k, ak in a_seeds.items() if k != 0}


def table(a_seeds: dict[int, np.ndarray], deltas: dict[int, float], transitions: int, price: float) -> list[dict]:
    """One row per K: the δ used, mean a_K, U at the measured ``price``, the prices (per UAV-slot
    and as a factor of ``price``) over which G chooses K, and K's tie with all-virtual."""
    a = {k: float(np.mean(v)) for k, v in a_seeds.items()}
    ranges = chosen_ranges(a, transitions)
    ties = tie_with_virtual(a_seeds, transitions) if 0 in a_seeds else {}
    rows = []
    for k in sorted(a):
        lo, hi = ranges[k]
        rows.append({"k": k, "delta": deltas[k], "a": a[k], "u_at_price": a[k] - k * transitions * price,
                     "chosen": lo < hi, "lo": lo, "hi": hi, "lo_factor": lo / price if price else math.nan,
                     "hi_factor": hi / price if price else math.nan, "tie_with_virtual": ties.get(k)})
    return rows
