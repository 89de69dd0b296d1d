"""summary.md: each of the paper's claims beside what was measured, with 95 % intervals."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from mavtwin.experiments.stats import mean_ci


def _fmt(mc: tuple[float, float]) -> str:
    m, h = mc
    return f"{m:.1f} ± {h:.1f}" if np.isfinite(h) else f"{m:.1f}"


def _verdict(ok: bool) -> str:
    return "**agrees**" if ok else "**disagrees**"


def write_summary(out: Path, sc, plan, mc, runs, by, points, sur, util, sweeps, default, refs, seconds, ray_address) -> Path:
    m = sc.uavs.count
    allp = (m, 0.0)
    r = {p: mean_ci(x["sum_rate"] for x in by[p]) for p in points}
    n = len(plan.seeds)
    lines = [
        f"# mavtwin reproduce: scenario `{sc.name}`",
        "",
        f"{len(runs)} training runs: {len(points)} (K, δ) points × seeds {list(plan.seeds)}, {plan.steps} transitions each "
        f"over {plan.n_envs} batched worlds, tuned DQN, physical UAVs in-process (ideal backend). "
        f"Ran in {seconds:.0f} s on {'Ray at ' + ray_address if ray_address else 'a local process pool'}. "
        "Every R below is the trained greedy policy's average per-slot sum rate in the physical space "
        f"(noiseless), mean ± 95 % interval over the {n} seeds. Static bound {refs['static-placement bound']:.1f}, "
        f"fly-to-placement heuristic {refs['fly-to-placement heuristic']:.1f} per slot.",
        "",
        f"Measured training cost per physical UAV (MAVLink run, K = 1, same budget): {mc.kbyte_per_uav:.1f} kB of sync "
        f"traffic and {mc.kjoule_per_uav:.1f} kJ of battery energy. Surrogate fit: RMSE {sur.rmse:.2f} over "
        f"{sur.points} runs, δ span {sur.delta_range[0]:g}–{sur.delta_range[1]:g}.",
        "",
        "| K | δ | R (physical space) | utility U |",
        "| --- | --- | --- | --- |",
    ]
    for p in points:
        u = util.get(p)
        lines.append(f"| {p[0]} | {p[1]:g} | {_fmt(r[p])} | {_fmt(u) if u else ''} |")
    lines += ["", "## The paper's claims", ""]

    # 1. more virtual UAVs -> worse convergence (δ = 0.8)
    seq = [allp] + [(m - j, 0.8) for j in range(1, m + 1)]
    means = [r[p][0] for p in seq]
    drops = sum(b < a for a, b in zip(means, means[1:]))
    sep = r[allp][0] - r[allp][1] > r[(0, 0.8)][0] + r[(0, 0.8)][1]
    lines += [f"1. *More virtual UAVs → worse convergence* (Fig 2). R from all-physical to {m} virtual at δ = 0.8: "
              + ", ".join(_fmt(r[p]) for p in seq) + f". It falls at {drops} of {len(seq) - 1} steps; all-physical against "
              f"all-virtual {'is' if sep else 'is not'} separated by the intervals. "
              + _verdict(drops >= (len(seq) - 1) / 2 and means[0] > means[-1]), ""]
    # 2. more noise -> worse convergence
    seq = [(0, d) for d in plan.deltas]
    means = [r[p][0] for p in seq]
    drops = sum(b < a for a, b in zip(means, means[1:]))
    bias = {d: mean_ci(x["twin_bias_per_slot"] for x in by[(0, d)]) for d in plan.deltas}
    lines += [f"2. *More noise → worse convergence* (Fig 3). R with {m} virtual UAVs at δ = "
              + ", ".join(f"{d:g}: {_fmt(r[(0, d)])}" for d in plan.deltas) + f". It falls at {drops} of {len(seq) - 1} steps. "
              + _verdict(means[-1] < means[0] and drops >= (len(seq) - 1) / 2), "",
              "   Finding: the twin's reward is biased upward, because a user takes the max over noisy rates. Mean twin "
              "reward minus the true sum rate per slot during training: "
              + ", ".join(f"δ = {d:g}: {_fmt(bias[d])}" for d in plan.deltas)
              + ". A noisy twin makes virtual UAVs look better than they are.", ""]
    # 3. the twin beats all-physical on utility
    twins = {p: u for p, u in util.items() if p != allp}
    best = max(twins, key=lambda p: twins[p][0])
    lines += [f"3. *The twin beats all-physical on utility* (Fig 4). All-physical U = {_fmt(util[allp])}; the best twin, "
              f"K = {best[0]} at δ = {best[1]:g}, U = {_fmt(twins[best])}; {sum(u[0] > util[allp][0] for u in twins.values())} "
              f"of {len(twins)} twins beat all-physical on the mean. " + _verdict(twins[best][0] > util[allp][0]), ""]
    # 4. G's choice is best across alpha and beta
    for field, fig in (("alpha", "Fig 5"), ("beta", "Fig 6")):
        s = sweeps[field]["series"]
        keys = list(s)
        g, o = np.array(s[keys[2]]), np.array(s[keys[3]])
        wins = int(sum(g[i] >= max(s[keys[0]][i], s[keys[1]][i]) - 1e-9 for i in range(len(g))))
        gap = float(np.max(o - g))
        lines += [f"4{'a' if field == 'alpha' else 'b'}. *G's choice is best across {field}* ({fig}). Over {len(g)} values of "
                  f"{field}, G's choice has the highest utility at {wins}; its largest shortfall from the oracle's grid "
                  f"search is {gap:.2f}. G's and the oracle's utilities are the surrogate's prediction; the two baselines "
                  "are measured. " + _verdict(wins == len(g)), ""]
    gk, gd, _ = default["g"]
    o = default["oracle"]
    edge = np.isclose(o["delta"], sur.delta_range[0], rtol=0.02) or np.isclose(o["delta"], sur.delta_range[1], rtol=0.02)
    corner = o["k"] == m or (o["k"] == 0 and edge)  # all-physical needs no twin: a trivial trade-off
    lines += ["## The default trade-off", "",
              f"With the scenario's weights, G picks K = {gk}, δ = {gd:.2f}; the oracle picks K = {o['k']}, δ = {o['delta']:.2f} "
              f"(predicted U {o['utility']:.1f}). The optimum {'is at a corner of' if corner else 'is not at a corner of'} "
              f"the (K, δ) range{' (δ on its edge)' if edge and not corner else ''}.", ""]
    lines += ["Figures: " + ", ".join(f"`{n}.png` (`{n}.csv`)" for n in ("fig2_virtual_uavs", "fig3_noise", "fig4_utility", "fig5_alpha", "fig6_beta")) + ".",
              "Measurements with seeds and budgets: `measurements.json`; the fit: `surrogate.json`; G: `g.pt`.", ""]
    path = out / "summary.md"
    path.write_text("\n".join(lines))
    return path
