"""The twin's tolerance: the δ at which the physical-space R falls a given fraction below
all-physical, with a bootstrap interval over seeds; and δ read as relative noise. Pure."""

from __future__ import annotations

import math

import numpy as np


def drop(base, runs) -> np.ndarray:
    """Relative drop of R per δ: ``base`` (S,) all-physical per seed, ``runs`` (D, S) in the
    same seed order. (mean_s base - mean_s run) / mean_s base, shape (D,)."""
    b = float(np.mean(base))
    return (b - np.mean(np.asarray(runs, dtype=float), axis=-1)) / b


def crossing(deltas, drops, level: float) -> float:
    """The δ where the drop first reaches ``level``, interpolated in log δ; inf if never,
    the first δ if already there."""
    deltas, drops = np.asarray(deltas, dtype=float), np.asarray(drops, dtype=float)
    hit = np.flatnonzero(drops >= level)
    if not len(hit):
        return math.inf
    i = int(hit[0])
    if i == 0:
        return float(deltas[0])
    x0, x1, y0, y1 = math.log(deltas[i - 1]), math.log(deltas[i]), drops[i - 1], drops[i]
    return float(math.exp(x0 + (level - y0) / (y1 - y0) * (x1 - x0)))


def tolerance(deltas, base, runs, level: float, n_boot: int = 2000, rng_seed: int = 0) -> dict:
    """The δ of a ``level`` drop (e.g. 0.01), and its 95 % bootstrap interval over seeds
    (a resample keeps a seed's all-physical and twin runs together). inf: not reached."""
    base, runs = np.asarray(base, dtype=float), np.asarray(runs, dtype=float)
    point = crossing(deltas, drop(base, runs), level)
    rng = np.random.default_rng(rng_seed)
    s = len(base)
    boots = []
    for _ in range(n_boot):
        i = rng.integers(0, s, s)
        boots.append(crossing(deltas, drop(base[i], runs[:, i]), level))
    lo, hi = np.quantile(boots, [0.025, 0.975], method="inverted_cdf")  # no interpolation: inf stays inf
    return {"level": level, "delta": point, "lo": float(lo), "hi": float(hi), "reached": math.isfinite(point)}


def relative_noise(delta, mean_rate: float, n_noisy: int = 1) -> np.ndarray:
    """σ over the mean rate it is added to: sqrt(n_noisy δ) / mean_rate. For per-pair noise
    the rate is a user's from its serving UAV (n_noisy 1); for reward noise the slot's sum
    rate (n_noisy the virtual UAVs, eq. 5)."""
    return np.sqrt(n_noisy * np.asarray(delta, dtype=float)) / mean_rate
