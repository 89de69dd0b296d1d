"""The paper's figures from a reproduce: each a PNG with 95 % bands over seeds and the seed
count in its title, and a CSV of the per-seed values it plots."""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np
from matplotlib.ticker import NullFormatter

from mavtwin.experiments.break_even import choice_at
from mavtwin.experiments.claims import Results
from mavtwin.experiments.design import PER_PAIR, REWARD
from mavtwin.experiments.stats import half_width, mean_ci
from mavtwin.experiments.tolerance import relative_noise
from mavtwin.plots import figure, legend_outside, moving_average, save

NAMES = ("fig2_virtual_uavs", "fig2_past_tolerance", "fig3_noise", "fig3_convergence", "fig4_utility", "fig5_alpha", "fig6_beta",
         "fig7_break_even")


def _csv(path: Path, header: list[str], rows) -> Path:
    with path.open("w", newline="") as f:
        w = csv.writer(f)
        w.writerow(header)
        w.writerows(rows)
    return path


def _band(ax, x, per_seed, label: str, **kw):
    """Mean over seeds and its 95 % interval band; ``per_seed`` (S, len(x))."""
    y = np.asarray(per_seed, dtype=float)
    mean = y.mean(axis=0)
    line, = ax.plot(x, mean, label=f"{label}", **kw)
    if len(y) > 1:
        h = half_width(y)
        ax.fill_between(x, mean - h, mean + h, color=line.get_color(), alpha=0.2, lw=0)
    return line


def _refs(ax, res: Results) -> None:
    ax.axhline(res.bound, ls="--", lw=1, color="k", label="static-placement bound")
    ax.axhline(res.heuristic, ls=":", lw=1.2, color="tab:red", label="fly-to-placement heuristic")


def curves(out: Path, name: str, title: str, res: Results, points) -> list[Path]:
    """Convergence in one basis: the greedy policy's R in the physical space against
    transitions (each run's learning curve), the mean over seeds thin, its moving average
    bold with a 95 % band; the random-headings floor, the heuristic and the bound beside it."""
    fig, ax = figure(8, 4.5)
    rows = []
    k = 1
    for p in points:
        runs = res.by[p]
        n = min(len(r["curve"]) for r in runs)
        x = np.asarray(runs[0]["curve_steps"][:n])
        y = np.array([r["curve"][:n] for r in runs])
        k = max(1, n // 8)
        raw, = ax.plot(x, y.mean(axis=0), lw=0.6, alpha=0.45)
        smooth = [moving_average(c, k) for c in y]
        _band(ax, x[k - 1:], smooth, res.label(p), lw=1.8, color=raw.get_color())
        rows += [[res.label(p), r["seed"], int(x[e]), r["curve"][e]] for r in runs for e in range(n)]
    _refs(ax, res)
    ax.axhline(res.floor, ls="-.", lw=1, color="0.4", label="random headings (flown in the physical space)")
    ax.set_xlabel("transitions")
    ax.set_ylabel("greedy policy's R in the physical space\n(per-slot sum rate, bit/s/Hz)")
    ax.set_title(f"{title} ({len(res.plan.seeds)} seeds; thin: mean, bold: moving average of {k} points, 95 % band)", fontsize=9)
    legend_outside(ax)
    return [save(fig, out / f"{name}.png"), _csv(out / f"{name}.csv", ["series", "seed", "transitions", "physical_R_per_slot"], rows)]


def noise(out: Path, res: Results) -> list[Path]:
    """Fig 3: R against δ for both noise models, the tolerance marked; below, the twin's reward bias."""
    fig, (ax, bx) = figure(8, 6.5, rows=2)
    rows = []
    base = res.R(res.allp)
    for model, color in ((PER_PAIR, "tab:blue"), (REWARD, "tab:orange")):
        g = res.grid(model)
        R = np.array([res.R((0, d, model)) for d in g]).T  # (S, D)
        B = np.array([res.bias((0, d, model)) for d in g]).T
        _band(ax, g, R, f"{res.m} virtual, {model} noise", color=color, marker="o", ms=3)
        _band(bx, g, B, f"{model} noise", color=color, marker="o", ms=3)
        for lvl, ls in ((0.01, "--"), (0.05, ":")):
            t = res.tol[model][lvl]
            if t["reached"]:
                ax.axvline(t["delta"], color=color, ls=ls, lw=1, label=f"{model}: {100 * lvl:.0f} % below all-physical at δ = {t['delta']:.3g}")
        for j, d in enumerate(g):
            rel = relative_noise(d, res.mean_pair_rate) if model == PER_PAIR else relative_noise(d, res.bound, res.m)
            rows += [[model, d, float(rel), s, R[i, j], B[i, j]] for i, s in enumerate(res.plan.seeds)]
    mu, h = mean_ci(base)
    ax.axhspan(mu - h, mu + h, color="0.5", alpha=0.25, label="all-physical (95 % band)")
    _refs(ax, res)
    ax.set_xscale("log")
    ax.set_ylabel("physical-space R per slot")
    ax.set_title(f"Fig 3: convergence vs twin noise ({len(res.plan.seeds)} seeds, 95 % bands)", fontsize=9)
    top = ax.secondary_xaxis("top", functions=(lambda d: np.sqrt(np.maximum(d, 1e-12)) / res.mean_pair_rate,
                                              lambda r: (np.asarray(r) * res.mean_pair_rate) ** 2))
    top.set_xlabel("per-pair relative noise σ / mean served rate", fontsize=8)
    legend_outside(ax)
    bx.set_yscale("symlog", linthresh=1.0)
    bx.set_xlabel("twin noise δ ((bit/s/Hz)²)")
    bx.set_ylabel("twin reward − true sum rate\nper slot (training)")
    legend_outside(bx)
    return [save(fig, out / "fig3_noise.png"),
            _csv(out / "fig3_noise.csv", ["noise_model", "delta", "relative_noise", "seed", "sum_rate_per_slot", "twin_bias_per_slot"], rows)]


def bars(out: Path, res: Results, points) -> list[Path]:
    """Fig 4: measured utility per configuration under the scenario's weights, mean and 95 % interval."""
    fig, ax = figure(8, 4.5)
    us = [res.U(p, res.ref) for p in points]
    means = [u.mean() for u in us]
    errs = [half_width(u) for u in us]
    g = res.default_point()
    colors = ["tab:gray" if p == res.allp else "tab:green" if p == g else "tab:blue" for p in points]
    ax.bar(range(len(points)), means, yerr=errs, capsize=3, color=colors)
    ax.set_xticks(range(len(points)), [res.label(p) + (" [G's choice]" if p == g else "") for p in points], rotation=40, ha="right", fontsize=7)
    lo, hi = min(means), max(means)
    ax.set_ylim(lo - 0.15 * max(hi - lo, 1.0), hi + 0.1 * max(hi - lo, 1.0))
    ax.set_ylabel("network utility U (measured)")
    ax.set_title(f"Fig 4: network utility, all-physical vs twins ({len(res.plan.seeds)} seeds, 95 % intervals)", fontsize=9)
    rows = [[res.label(p), s, float(u[i])] for p, u in zip(points, us) for i, s in enumerate(res.plan.seeds)]
    return [save(fig, out / "fig4_utility.png"), _csv(out / "fig4_utility.csv", ["configuration", "seed", "utility"], rows)]


def sweep(out: Path, res: Results, field: str) -> list[Path]:
    """Figs 5-6: measured utility against one cost weight: G's choice, the two baselines;
    G's surrogate prediction and the oracle's as markers."""
    s = res.sweep(field)["rows"]
    xs = np.abs([r["x"] for r in s])  # beta < 0: drawn as -beta on a log axis
    fig, ax = figure(8, 4.5)
    rows = []
    for key, label, color in (("g", "G's choice (measured)", "tab:green"), ("all-physical", "all-physical (measured)", "tab:gray"),
                              ("fixed twin", f"fixed twin: {res.m} virtual, δ = {res.plan.paper_delta:g} (measured)", "tab:blue"),
                              ("best other measured", "the best measured point other than G's choice", "tab:purple")):
        per_seed = np.array([r[key] for r in s]).T
        _band(ax, xs, per_seed, label, color=color, marker="o", ms=3)
        rows += [[r["x"], key, seed, float(r[key][i])] for r in s for i, seed in enumerate(res.plan.seeds)]  # the weight itself
    ax.plot(xs, [r["g_predicted"] for r in s], "x", color="tab:green", ms=7, label="G's choice (surrogate prediction)")
    ax.plot(xs, [r["oracle"]["utility"] for r in s], "+--", color="k", lw=0.8, ms=8, label="oracle grid search (surrogate prediction)")
    rows += [[r["x"], "g_predicted", "", r["g_predicted"]] for r in s] + [[r["x"], "oracle_predicted", "", r["oracle"]["utility"]] for r in s]
    ax.set_xscale("log")
    ax.set_xticks(xs, [f"{x:g}" for x in xs], fontsize=7)
    ax.xaxis.set_minor_formatter(NullFormatter())  # the weights themselves label the axis, nothing between
    ax.set_xlabel(field if field != "beta" else "−beta (beta < 0: how fast a noisier twin gets cheaper)")
    ax.set_ylabel("network utility U")
    fig_no = 5 if field == "alpha" else 6
    ax.set_title(f"Fig {fig_no}: utility vs {field} ({len(res.plan.seeds)} seeds, 95 % bands)", fontsize=9)
    legend_outside(ax)
    name = f"fig{fig_no}_{field}"
    return [save(fig, out / f"{name}.png"), _csv(out / f"{name}.csv", [field, "series", "seed", "utility"], rows)]


def break_even(out: Path, res: Results) -> list[Path]:
    """Fig 7: G's K against the price of a physical UAV-slot (a factor times the measured one),
    with U of each K at its best measured δ on a second panel."""
    be = res.break_even()
    p0, t, a = be["price"], be["transitions"], be["a"]
    f = np.geomspace(1e-3, 1e2, 400)
    ks = [choice_at(a, t, p0 * x) for x in f]
    fig, (ax, bx) = figure(8, 6, rows=2)
    ax.step(f, ks, where="post", color="tab:green", lw=2, label="G's K (best measured δ at each K)")
    ax.axvline(1.0, color="k", ls="--", lw=1, label="the measured price")
    ax.set_xscale("log")
    ax.set_yticks(range(res.m + 1))
    ax.set_ylabel("physical UAVs K")
    ax.set_title(f"Fig 7: the price at which a physical UAV pays ({res.sc.name}, {len(res.plan.seeds)} seeds)", fontsize=9)
    legend_outside(ax)
    rows = [[float(x), float(p0 * x), k] for x, k in zip(f, ks)]
    for k in sorted(a):
        bx.plot(f, a[k] - k * t * p0 * f, label=f"K = {k}")
    bx.axvline(1.0, color="k", ls="--", lw=1)
    bx.set_xscale("log")
    bx.set_xlabel("price of a physical UAV-slot (× its measured traffic and energy at the scenario's weights)")
    bx.set_ylabel("U (mean over seeds)")
    legend_outside(bx)
    return [save(fig, out / "fig7_break_even.png"), _csv(out / "fig7_break_even.csv", ["price_factor", "price_per_uav_slot", "g_k"], rows)]


def draw_all(out: Path, res: Results) -> list[Path]:
    m, pp, d0 = res.m, PER_PAIR, res.plan.paper_delta

    def fig2(d: float) -> list:
        return [res.allp] + [(k, d, pp) for k in range(m - 1, -1, -1)]

    files = curves(out, "fig2_virtual_uavs", f"Fig 2: convergence vs virtual UAVs (δ = {d0:g})", res, fig2(d0))
    files += curves(out, "fig2_past_tolerance", f"Fig 2 past the 1 % tolerance (δ = {res.d2:g})", res, fig2(res.d2))
    files += noise(out, res)
    g = res.grid(pp)
    files += curves(out, "fig3_convergence", f"Fig 3: convergence vs twin noise ({m} virtual, per pair)", res,
                    [res.allp] + [(0, d, pp) for d in dict.fromkeys(g[::2] + g[-1:])])
    twins = [(0, d, pp) for d in g] + [(k, d, pp) for d in dict.fromkeys((d0, res.d2)) for k in range(1, m)]
    files += bars(out, res, list(dict.fromkeys([res.allp, res.default_point()] + twins)))
    files += sweep(out, res, "alpha") + sweep(out, res, "beta") + break_even(out, res)
    return files
