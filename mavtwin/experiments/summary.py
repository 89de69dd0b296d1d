"""summary.md: each of the paper's claims as a paired difference with its interval and
verdict, the twin's tolerance, the training cost measured and priced, and G measured."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from mavtwin.experiments.claims import Results
from mavtwin.experiments.design import PER_PAIR, REWARD
from mavtwin.experiments.figures import NAMES
from mavtwin.experiments.stats import mean_ci, paired
from mavtwin.experiments.tolerance import relative_noise
from mavtwin.planner.oracle import indistinct


def _ci(x) -> str:
    m, h = mean_ci(x)
    return f"{m:.1f} ± {h:.1f}" if np.isfinite(h) else f"{m:.1f}"


def _delta(t: dict) -> str:
    if not t["reached"]:
        return "not reached in the sweep"
    hi = "beyond the sweep" if math.isinf(t["hi"]) else f"{t['hi']:.3g}"
    return f"{t['delta']:.3g} (95 % interval {t['lo']:.3g} to {hi})"


def write_summary(out: Path, res: Results, seconds: float, ray_address: str | None, kept: int = 0) -> Path:
    sc, plan, mc, m = res.sc, res.plan, res.mc, res.m
    cal = res.calibration
    runs = sum(len(v) for v in res.by.values())
    lines = [f"# mavtwin reproduce: scenario `{sc.name}`", ""]
    if not plan.resolve:
        lines += ["**A smoke test (`--quick`)**: too few seeds and transitions to decide anything, so every verdict is "
                  "\"not resolved\". The full run (`mavtwin reproduce`) decides.", ""]
    lines += [
        f"{runs} training runs: {len(res.by)} (K, δ, noise model) points × seeds {list(plan.seeds)}, {plan.steps} transitions "
        f"each over {plan.n_envs} batched worlds, tuned DQN, physical UAVs in-process (ideal backend). Ran in {seconds:.0f} s "
        f"on {'Ray at ' + ray_address if ray_address else 'a local process pool'}"
        f"{f', with {kept} runs kept from an earlier invocation (runs.jsonl), so the time is not a full run' if kept else ''}. R is the trained greedy policy's average "
        f"per-slot sum rate in the physical space (noiseless). Static bound {res.bound:.1f}, fly-to-placement heuristic "
        f"{res.heuristic:.1f} per slot.",
        "",
        "**The verdict rule**, one for every claim: the claim is the sign of a paired difference over the common seeds "
        "(under one seed every configuration shares the network's initialisation, the exploration stream and the noise key). "
        "Its 95 % interval decides: *agrees* when it excludes 0 in the paper's direction, *disagrees* when it excludes 0 the "
        "other way, otherwise *not resolved*, with the smallest effect these seeds would detect (5 % two-sided, 80 % power).",
        "",
        "## The paper's claims", "",
        "| figure | claim | paired difference | mean | 95 % interval | verdict | detectable at this seed count |",
        "| --- | --- | --- | --- | --- | --- | --- |",
    ]
    for c in res.claims():
        p = c.result
        lines.append(f"| {c.figure} | {c.statement} | {c.comparison} | {p.mean:+.2f} | [{p.lo:.2f}, {p.hi:.2f}] | **{p.verdict}** | "
                     f"{p.mde:.2f} |")
    lines += ["", "## The twin's tolerance", "",
              f"The δ at which the physical-space R falls 1 % and 5 % below all-physical ({_ci(res.R(res.allp))}), all "
              "UAVs virtual; log-linear between grid points, 95 % interval from a bootstrap over seeds. δ as relative noise: "
              f"per pair, σ = √δ over a user's mean rate from its serving UAV ({res.mean_pair_rate:.2f} bit/s/Hz); on the "
              f"reward, √(Mδ) over the slot's sum rate ({res.bound:.0f}).", ""]
    floor = np.array([r["curve"][0] for rs in res.by.values() for r in rs])  # the first episode: ε near 1, random headings
    top = res.R(res.allp).mean()
    for model in (PER_PAIR, REWARD):
        t = res.tol[model]
        far = res.grid(model)[-1]
        kept = (res.R((0, far, model)).mean() - floor.mean()) / (top - floor.mean())
        lines.append(f"- **{model}**: 1 %: {_delta(t[0.01])}; 5 %: {_delta(t[0.05])}. At the sweep's largest δ ({far:g}) R "
                     f"keeps {100 * kept:.0f} % of the way from random headings to all-physical.")
    lines += ["", f"Collapse would be R falling to that of random headings: {floor.mean():.1f} per slot (every run's first "
              "training episode, flown at ε ≥ 0.9 in the full run)."]
    lines += ["", "| noise model | δ | relative noise σ/rate | R | R − all-physical (paired) | twin reward bias per slot |",
              "| --- | --- | --- | --- | --- | --- |"]
    for model in (PER_PAIR, REWARD):
        for d in res.grid(model):
            p = (0, d, model)
            rel = relative_noise(d, res.mean_pair_rate) if model == PER_PAIR else relative_noise(d, res.bound, m)
            diff = paired(res.R(p), res.R(res.allp), resolve=False)
            lines.append(f"| {model} | {d:g} | {float(rel):.3g} | {_ci(res.R(p))} | {diff.mean:+.1f} ± {diff.half:.1f} | {_ci(res.bias(p))} |")
    lines += ["", "Finding: the twin's reward is biased upward, because a user takes the max over noisy rates (per-pair "
              "noise); noise on the reward has no such bias. A noisy twin makes virtual UAVs look better than they are.", "",
              "## Fig 2: R against the number of virtual UAVs", "", "| K physical | " + " | ".join(f"δ = {d:g}" for d in (plan.paper_delta, res.d2)) + " |",
              "| --- | --- | --- |"]
    for k in range(m, -1, -1):
        cells = [_ci(res.R((k, 0.0 if k == m else d, PER_PAIR))) for d in (plan.paper_delta, res.d2)]
        lines.append(f"| {k} | " + " | ".join(cells) + " |")
    lines += ["", "## Training cost, measured and priced", "",
              f"Measured on MAVLink: K = 1 trained with its physical UAV in {cal['mavlink_worlds']} of {plan.n_envs} worlds at the "
              f"sweep's budget: {cal['training_traffic_bytes'] / 1000:.1f} kB of sync traffic and {cal['training_energy_j'] / 1000:.1f} kJ "
              f"over {cal['training_measured_uav_slots']} UAV-slots, so {1000 * mc.kbyte_per_uav_slot:.1f} B and "
              f"{1000 * mc.kjoule_per_uav_slot:.1f} J per physical UAV-slot (bring-up and homing included).", "",
              f"Priced: a transition with K physical UAVs stands for K UAV-slots of real flight, whichever world it came from, so "
              f"one physical UAV over a {plan.steps}-transition run is priced at {mc.kbyte_per_uav:.0f} kB and {mc.kjoule_per_uav:.0f} kJ "
              f"({cal['training_physical_uav_slots']} UAV-slots; {cal['training_physical_uav_slots'] / cal['training_measured_uav_slots']:.0f}× "
              "what was flown). The assumption: every world's physical UAVs would fly, talk and spend as the measured one did.", "",
              "## G, judged on measurements", "",
              f"Surrogate P̂(K, δ) fitted to {res.sur.points} per-pair runs over δ {res.sur.delta_range[0]:g}–{res.sur.delta_range[1]:g}: "
              f"RMSE {res.sur.rmse:.1f}; its 95 % band (bootstrap over seeds) at G's default choice is "
              f"{np.subtract(*res.sur.interval(*res.choices[('alpha', 1.0)]['g'])[::-1]):.1f} wide. G's choices are snapped to "
              f"{plan.snap_per_decade} δ a decade and trained there under every seed; U below is measured (± 95 % interval), "
              "with G's surrogate prediction beside it.", ""]
    for field in ("alpha", "beta"):
        lines += [f"| {field} | G's choice (measured at) | U at G's choice | predicted | all-physical | fixed twin (δ = "
                  f"{plan.paper_delta:g}) | oracle (predicted) |", "| --- | --- | --- | --- | --- | --- | --- |"]
        for row in res.sweep(field)["rows"]:
            k, d, _ = row["g_point"]
            o = row["oracle"]
            lines.append(f"| {row['x']:g} | K = {k}, δ = {d:g} | {_ci(row['g'])} | {row['g_predicted']:.1f} | {_ci(row['all-physical'])} | "
                         f"{_ci(row['fixed twin'])} | K = {o['k']}, δ = {o['delta']:.3g}: {o['utility']:.1f} |")
        lines.append("")
    c = res.choices[("alpha", 1.0)]
    o = c["oracle"]
    edge = res.sur.delta_range
    on_edge = any(np.isclose(o["delta"], e, rtol=0.02) for e in edge)
    corner = o["k"] == m or (o["k"] == 0 and on_edge)
    tie = indistinct(res.sur, res.ref, mc)
    lines += ["## The default trade-off", "",
              f"With the scenario's weights G picks K = {c['g'][0]}, δ = {c['g'][1]:.3g} (measured at δ = {c['point'][1]:g}); the oracle "
              f"picks K = {o['k']}, δ = {o['delta']:.3g} (predicted U {o['utility']:.1f}). The optimum "
              f"{'is at a corner of' if corner else 'is not at a corner of'} the (K, δ) range. Cannot be told apart from the best "
              "(predicted U within the surrogate's 95 % interval of the best's): "
              + "; ".join(f"K = {t['k']}, δ {t['delta_min']:.3g}–{t['delta_max']:.3g}" for t in tie) + ".", "",
              "Figures (each CSV holds the per-seed values): " + ", ".join(f"`{f}.png`" for f in NAMES) + ".",
              "Runs with seeds and budgets: `runs.jsonl` and `measurements.json`; the fit: `surrogate.json`; G: `g.pt`.", ""]
    path = out / "summary.md"
    path.write_text("\n".join(lines))
    return path

