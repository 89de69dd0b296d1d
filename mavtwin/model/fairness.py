"""How evenly a policy serves its users, beside the sum rate it maximises: pure functions of
each user's mean rate over an episode (its best UAV's rate, slot by slot, averaged)."""

from __future__ import annotations

import numpy as np


def user_means(rates: np.ndarray) -> np.ndarray:
    """(N,) each user's mean rate over the slots, from rates (slots, N, M), bit/s/Hz."""
    return np.asarray(rates, dtype=float).max(axis=-1).mean(axis=0)


def jain(x: np.ndarray) -> float:
    """Jain's fairness index (sum x)^2 / (N sum x^2): 1 when every user gets the same, 1/N when one gets all."""
    x = np.asarray(x, dtype=float)
    sq = float((x * x).sum())
    return float(x.sum() ** 2 / (len(x) * sq)) if sq > 0 else 1.0


def summary(rates: np.ndarray) -> dict:
    """The figures a report shows: R (the per-slot sum rate), the 5th-percentile and the worst
    user's mean rate, and Jain's index over the users' means."""
    u = user_means(rates)
    return {"sum_rate": float(u.sum()), "p5_user_rate": float(np.percentile(u, 5)), "min_user_rate": float(u.min()),
            "jain_index": jain(u)}
