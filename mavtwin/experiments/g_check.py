"""G kept honest: where the surrogate cannot tell its top candidates apart, G measures them
and picks the best measured; its choice is then checked against every point of its space
that the sweep measured.

For one set of weights, G's candidates are its own (snapped) proposal and the measuring
grid's points whose predicted U lies within the surrogate's 95 % interval of the best
predicted one, the highest predicted first. G's choice is the candidate with the highest
mean measured U. The check is a paired difference over the seeds against the best measured
point of G's space (all-physical, and every per-pair K < M point inside the fitted δ span).
"""

from __future__ import annotations

import math

import numpy as np

from mavtwin.experiments.design import PER_PAIR, Point, snap
from mavtwin.model.costs import MeasuredCosts, Weights, planned_utility
from mavtwin.planner.surrogate import Surrogate


def snapped_grid(sur: Surrogate, per_decade: int) -> list[Point]:
    """Every point of the measuring grid inside G's space: K = 0..M-1 at δ on ``per_decade``
    steps a decade over the fitted span, and all-physical."""
    lo, hi = sur.delta_range
    step = 1.0 / per_decade
    exps = np.arange(math.ceil(math.log10(max(lo, 1e-3)) / step - 1e-9), math.floor(math.log10(max(hi, 1e-3)) / step + 1e-9) + 1)
    deltas = sorted({snap(0, 10 ** (e * step), sur.m, per_decade)[1] for e in exps})
    return [(k, d, PER_PAIR) for k in range(sur.m) for d in deltas] + [(sur.m, 0.0, PER_PAIR)]


def candidates(sur: Surrogate, w: Weights, mc: MeasuredCosts, per_decade: int, proposal: Point, limit: int) -> list[Point]:
    """G's proposal first, then up to ``limit`` grid points that the surrogate cannot tell apart
    from its best (predicted U at or above the best's, with P̂ at the lower edge of its band)."""
    grid = snapped_grid(sur, per_decade)
    k = np.array([p[0] for p in grid], dtype=float)
    d = np.array([p[1] for p in grid])
    u = planned_utility(w.array(), sur.predict(k, d), k, d, mc, sur.m)
    best = int(np.argmax(u))
    lo, _ = sur.interval(k[best], d[best]) if sur.boot else (sur.predict(k[best], d[best]), None)
    floor = float(planned_utility(w.array(), lo, k[best], d[best], mc, sur.m))
    top = [grid[i] for i in np.argsort(-u) if u[i] >= floor][:limit]
    return list(dict.fromkeys([proposal, *top]))


def in_space(p: Point, sur: Surrogate) -> bool:
    """Whether a measured point lies in G's space: per-pair noise, all-physical or a δ in the fitted span."""
    k, d, model = p[:3]
    return model == PER_PAIR and (k == sur.m or bool(sur.inside(d))) and len(p) == 3


def best_measured(U: dict[Point, np.ndarray], among) -> Point:
    """The point with the highest mean measured U among ``among`` (ties: the first)."""
    pts = [p for p in among if p in U]
    return max(pts, key=lambda p: float(np.mean(U[p])))
