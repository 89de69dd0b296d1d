"""The planner: the surrogate fit, G and the oracle on a synthetic surrogate whose optimum
is known, and `mavtwin plan`."""

import numpy as np
import pytest

from mavtwin.model.costs import MeasuredCosts, Weights
from mavtwin.model.costs import planned_utility as utility
from mavtwin.planner.g_net import train_g
from mavtwin.planner.oracle import grid_best
from mavtwin.planner.surrogate import Surrogate, fit

SUR = Surrogate(4, (2000.0, 0.0, -2.0, 0.0, 0.0, -60.0), (0.1, 20.0), 0.0, 10)
W = Weights(eta=1.0, alpha=100.0, beta=-1.0, zeta=30.0, per_kbyte=0.0, per_kjoule=0.0)
MC = MeasuredCosts(0.0, 0.0, 0)


def known_optimum():
    """Brute force on a dense grid: the truth G and the oracle are judged against."""
    d = np.geomspace(0.1, 20, 200_000)
    best = max((float(utility(W.array(), SUR.predict(k, d), k, d, MC, 4).max()), k,
                float(d[utility(W.array(), SUR.predict(k, d), k, d, MC, 4).argmax()])) for k in range(5))
    return best[1], best[2], best[0]


def test_known_optimum_is_interior():
    k, d, u = known_optimum()
    assert (k, round(d, 2)) == (3, 4.73)  # interior in K and in delta
    assert u - float(utility(W.array(), SUR.predict(4, 0.1), 4, 0.1, MC, 4)) > 10  # clearly better than all-physical


def test_oracle_and_g_find_the_known_optimum():
    k, d, u = known_optimum()
    o = grid_best(SUR, W, MC)
    assert o["k"] == k and o["delta"] == pytest.approx(d, rel=0.02) and o["utility"] == pytest.approx(u, abs=0.05)
    g = train_g(SUR, W, MC, steps=1500, seed=0)
    gk, gd, relaxed = g.choose(W)
    assert gk == k and gd == pytest.approx(d, rel=0.1)
    assert float(utility(W.array(), SUR.predict(gk, gd), gk, gd, MC, 4)) == pytest.approx(u, abs=0.5)
    # and it generalises: a much dearer physical UAV moves both to fewer of them
    dear = Weights(1.0, 100.0, -1.0, 60.0, 0.0, 0.0)
    assert g.choose(dear)[0] == grid_best(SUR, dear, MC)["k"] < k


def test_fit_recovers_a_model_in_its_family():
    rng = np.random.default_rng(0)
    k = np.repeat(np.arange(5), 8).astype(float)
    d = np.tile(np.geomspace(0.2, 12.8, 8), 5)
    d[k == 4] = 0.0
    perf = SUR.predict(k, d) + rng.normal(0, 0.5, len(k))
    s = fit(4, k, d, perf)
    assert s.rmse < 1.0 and np.allclose(s.predict(k, d), SUR.predict(k, d), atol=1.0)
    assert s.delta_range == (0.2, 12.8)
    with pytest.raises(ValueError, match="at least 6"):
        fit(4, k[:3], d[:3], perf[:3])


def test_the_bootstrap_band_covers_the_truth_and_narrows_with_seeds():
    rng = np.random.default_rng(1)
    pts = [(k, d) for k in range(4) for d in np.geomspace(0.2, 12.8, 5)] + [(4, 0.0)]

    def runs(n_seeds):
        k = np.array([p[0] for p in pts for _ in range(n_seeds)], dtype=float)
        d = np.array([p[1] for p in pts for _ in range(n_seeds)])
        seeds = np.tile(np.arange(n_seeds), len(pts))
        return k, d, seeds, SUR.predict(k, d) + rng.normal(0, 5.0, len(k))

    def fitted(n_seeds):
        k, d, seeds, perf = runs(n_seeds)
        return fit(4, k, d, perf, seeds=seeds, n_boot=200)

    few, many = fitted(3), fitted(12)
    lo, hi = many.interval(0, 3.2)
    assert lo < float(SUR.predict(0, 3.2)) < hi
    w_few = np.subtract(*few.interval(0, 3.2)[::-1])
    w_many = np.subtract(*many.interval(0, 3.2)[::-1])
    assert 0 < w_many < w_few
    assert many.inside(3.2) and not many.inside(50.0)
    k, d, _, perf = runs(1)
    assert fit(4, k, d, perf).boot == ()  # no seeds given: no band, and asking for one says so
    with pytest.raises(ValueError, match="no bootstrap"):
        fit(4, k, d, perf).interval(0, 3.2)


def test_bad_weights_name_the_field():
    with pytest.raises(ValueError, match="beta must be < 0"):
        Weights(1.0, 100.0, 0.5, 30.0, 0.0, 0.0)
    with pytest.raises(ValueError, match="zeta"):
        Weights(1.0, 100.0, -1.0, float("nan"), 0.0, 0.0)


def test_the_oracle_is_the_surrogates_best_between_grid_points_too():
    k, d, u = known_optimum()  # brute force, 200,000 points a K
    coarse = grid_best(SUR, W, MC, points=9)  # a coarse grid, each K's best cell refined
    assert coarse["k"] == k and coarse["utility"] >= u - 1e-6 and coarse["delta"] == pytest.approx(d, rel=1e-3)
    assert grid_best(SUR, W, MC)["utility"] >= u - 1e-6  # so no δ between its points beats it (G's continuous one neither)
