"""Grid search over (K, δ): the check on G. K in 0..M, δ on a log grid over the fitted span
(the surrogate is trusted only there). ``indistinct`` says where the optimum is uncertain."""

from __future__ import annotations

import numpy as np

from mavtwin.model.costs import MeasuredCosts, Weights, planned_utility
from mavtwin.planner.surrogate import Surrogate


def _grid(sur: Surrogate, points: int) -> tuple[np.ndarray, np.ndarray]:
    lo, hi = sur.delta_range
    deltas = np.geomspace(max(lo, 1e-3), max(hi, lo * 1.001, 1e-3), points)
    return np.meshgrid(np.arange(sur.m + 1, dtype=float), deltas, indexing="ij")


def grid_best(sur: Surrogate, w: Weights, mc: MeasuredCosts, points: int = 400) -> dict:
    kk, dd = _grid(sur, points)
    u = planned_utility(w.array(), sur.predict(kk, dd), kk, dd, mc, sur.m)
    i, j = np.unravel_index(np.argmax(u), u.shape)
    return {"k": int(kk[i, j]), "delta": float(dd[i, j]), "utility": float(u[i, j]), "performance": float(sur.predict(kk[i, j], dd[i, j]))}


def indistinct(sur: Surrogate, w: Weights, mc: MeasuredCosts, points: int = 120) -> list[dict]:
    """The (K, δ) that cannot be told apart from the best: their predicted utility lies within
    the surrogate's 95 % interval of the best's (U at the lower edge of the best's P̂ band).
    Per K, the δ span of such points."""
    kk, dd = _grid(sur, points)
    best = grid_best(sur, w, mc, points)
    lo, _ = sur.interval(best["k"], best["delta"])
    floor = float(planned_utility(w.array(), lo, best["k"], best["delta"], mc, sur.m))
    close = planned_utility(w.array(), sur.predict(kk, dd), kk, dd, mc, sur.m) >= floor
    out = []
    for i, k in enumerate(kk[:, 0]):
        ds = dd[i][close[i]]
        if len(ds):
            out.append({"k": int(k), "delta_min": float(ds.min()), "delta_max": float(ds.max()),
                        "share_of_delta_grid": float(close[i].mean())})
    return out
