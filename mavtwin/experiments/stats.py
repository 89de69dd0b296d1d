"""Means with 95 % confidence intervals over seeds (Student t), and a moving average."""

from __future__ import annotations

import math

import numpy as np

# two-sided 95 % Student-t quantiles by degrees of freedom (beyond 30: the normal's 1.96)
_T95 = {1: 12.706, 2: 4.303, 3: 3.182, 4: 2.776, 5: 2.571, 6: 2.447, 7: 2.365, 8: 2.306, 9: 2.262, 10: 2.228,
        12: 2.179, 15: 2.131, 20: 2.086, 25: 2.060, 30: 2.042}


def t95(dof: int) -> float:
    if dof < 1:
        return math.nan
    known = [d for d in _T95 if d <= dof]
    return _T95[max(known)] if dof <= 30 else 1.96


def mean_ci(xs) -> tuple[float, float]:
    """(mean, half-width of the 95 % interval); the half-width is nan for one sample."""
    x = np.asarray(list(xs), dtype=float)
    if len(x) == 0:
        return math.nan, math.nan
    if len(x) == 1:
        return float(x[0]), math.nan
    return float(x.mean()), float(t95(len(x) - 1) * x.std(ddof=1) / math.sqrt(len(x)))


def moving_average(x, k: int) -> np.ndarray:
    x = np.asarray(x, dtype=float)
    k = max(1, min(k, len(x)))
    return np.convolve(x, np.ones(k) / k, mode="valid")
