"""Grid search over (K, δ): the check on G. K in 0..M, δ on a log grid over the fitted span."""

from __future__ import annotations

import numpy as np

from mavtwin.model.costs import MeasuredCosts, Weights, planned_utility
from mavtwin.planner.surrogate import Surrogate


def grid_best(sur: Surrogate, w: Weights, mc: MeasuredCosts, points: int = 400) -> dict:
    lo, hi = sur.delta_range
    deltas = np.geomspace(max(lo, 1e-3), max(hi, lo * 1.001, 1e-3), points)
    ks = np.arange(sur.m + 1, dtype=float)
    kk, dd = np.meshgrid(ks, deltas, indexing="ij")
    u = planned_utility(w.array(), sur.predict(kk, dd), kk, dd, mc, sur.m)
    i, j = np.unravel_index(np.argmax(u), u.shape)
    return {"k": int(ks[i]), "delta": float(deltas[j]), "utility": float(u[i, j]), "performance": float(sur.predict(ks[i], deltas[j]))}
