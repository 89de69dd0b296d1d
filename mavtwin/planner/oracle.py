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


def _refine(f, lo: float, hi: float, iters: int = 80) -> float:
    """The log δ in [lo, hi] where ``f`` (of log δ) is largest, by golden-section search: the
    grid's best cell refined, so a δ between grid points cannot beat the oracle."""
    g = (np.sqrt(5.0) - 1.0) / 2.0
    a, b = lo, hi
    c, d = b - g * (b - a), a + g * (b - a)
    fc, fd = f(c), f(d)
    for _ in range(iters):
        if fc >= fd:
            b, d, fd = d, c, fc
            c = b - g * (b - a)
            fc = f(c)
        else:
            a, c, fc = c, d, fd
            d = a + g * (b - a)
            fd = f(d)
    return c if fc >= fd else d


def grid_best(sur: Surrogate, w: Weights, mc: MeasuredCosts, points: int = 400) -> dict:
    """The best (K, δ) of the surrogate's utility: a log grid, each K's best cell then refined
    between its neighbours (``_refine``)."""
    kk, dd = _grid(sur, points)
    u = planned_utility(w.array(), sur.predict(kk, dd), kk, dd, mc, sur.m)
    best = None
    for i, k in enumerate(kk[:, 0]):
        j = int(np.argmax(u[i]))
        lo, hi = np.log(dd[i, max(j - 1, 0)]), np.log(dd[i, min(j + 1, points - 1)])
        f = lambda x, k=k: float(planned_utility(w.array(), sur.predict(k, np.exp(x)), k, np.exp(x), mc, sur.m))  # noqa: E731
        x = _refine(f, lo, hi)
        d, ud = (float(np.exp(x)), f(x)) if f(x) >= u[i, j] else (float(dd[i, j]), float(u[i, j]))
        if best is None or ud > best["utility"]:
            best = {"k": int(k), "delta": d, "utility": ud, "performance": float(sur.predict(k, d))}
    return best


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
