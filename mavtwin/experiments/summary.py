"""summary.md: what a reproduce measured, in sections, every sentence computed from its
numbers (``findings``): the budget against the heuristic, each of the paper's claims as a
paired difference with its verdict, the twin's tolerance and bias, fig 2, the training
cost, G checked against what was measured, and the price at which a physical UAV pays."""

from __future__ import annotations

import math
from pathlib import Path

from mavtwin.agent.td_step import resolve_precision
from mavtwin.experiments import findings
from mavtwin.experiments.claims import Results
from mavtwin.experiments.design import PER_PAIR, REWARD
from mavtwin.experiments.figures import NAMES
from mavtwin.experiments.stats import DISAGREES, UNRESOLVED, fmt_ci, paired
from mavtwin.experiments.tolerance import relative_noise
from mavtwin.planner.oracle import indistinct
from mavtwin.run.provenance import line as made_by


def _delta(t: dict) -> str:
    if not t["reached"]:
        return "not reached in the sweep"
    hi = "beyond the sweep" if math.isinf(t["hi"]) else f"{t['hi']:.3g}"
    return f"{t['delta']:.3g} (95 % interval {t['lo']:.3g} to {hi})"


def _pt(p) -> str:
    k, d = p[0], p[1]
    return f"K = {k}" + (f", δ = {d:g}" if d else "")


def header(res: Results, seconds: float, where: str, kept: int) -> list[str]:
    sc, plan = res.sc, res.plan
    runs = sum(len(v) for v in res.by.values())
    cpu = sum(r.get("seconds", 0.0) for v in res.by.values() for r in v)
    out = [f"# mavtwin reproduce: scenario `{sc.name}`", "", made_by(), ""]
    if not plan.resolve:
        out += ["**A smoke test (`--quick`)**: too few seeds and transitions to decide anything, so every verdict is "
                "\"not resolved\". Every section is printed, so that the full run's layout can be checked.", ""]
    out += [f"{runs} training runs: {len(res.by)} (K, δ, noise model) points × seeds {list(plan.seeds)}, {plan.steps} transitions "
            f"each over {plan.n_envs} batched worlds, preset `{plan.preset or 'tuned'}` in {resolve_precision(plan.precision)}, physical UAVs in-process (ideal backend). "
            f"Ran in {seconds:.0f} s on {where}"
            + (f", with {kept} runs kept from an earlier invocation (runs.jsonl), so the time is not a full run" if kept else "")
            + f". The runs took {cpu:.0f} s of CPU in all ({cpu / runs:.1f} s each, one core each): on a cluster of N one-CPU "
            "workers the sweep takes about that over N, plus the serial part (the MAVLink calibration run, the fit, G, the "
            "figures). R is the trained greedy policy's average per-slot sum rate in the physical space (every UAV real and noiseless"
            + (", in the true world" if res.world else "") + f"). Static bound {res.bound:.1f}, fly-to-placement heuristic "
            f"{res.heuristic:.1f}, random headings {res.floor:.1f} per slot, all three in the same space.", ""]
    return out


def baseline(res: Results) -> list[str]:
    ok, text = findings.past_heuristic(res.R(res.allp), res.heuristic, res.plan.seeds)
    out = ["## Past the heuristic", "", text]
    if not ok:
        out.append("The claims below are decided on policies that do not beat a one-line rule: read them as about this "
                   "budget's training, not about the twin.")
    return out + [""]


def claims(res: Results) -> list[str]:
    out = ["## The paper's claims", "",
           "**The verdict rule**, one for every claim: the claim is the sign of a paired difference over the common seeds "
           "(under one seed every configuration shares the network's initialisation, the exploration stream and the noise key). "
           "Its 95 % interval decides: *agrees* when it excludes 0 in the paper's direction, *disagrees* when it excludes 0 the "
           "other way, otherwise *not resolved*, with the smallest effect these seeds would detect (5 % two-sided, 80 % power).", "",
           "| figure | claim | paired difference | mean | 95 % interval | verdict | detectable at this seed count |",
           "| --- | --- | --- | --- | --- | --- | --- |"]
    for c in res.claims():
        p = c.result
        out.append(f"| {c.figure} | {c.statement} | {c.comparison} | {p.mean:+.2f} | [{p.lo:.2f}, {p.hi:.2f}] | **{p.verdict}** | "
                   f"{p.mde:.2f} |")
    return out + [""]


def tolerance(res: Results) -> list[str]:
    m = res.m
    out = ["## The twin's tolerance", "",
           f"The δ at which the physical-space R falls 1 % and 5 % below all-physical ({fmt_ci(res.R(res.allp))}), all UAVs virtual; "
           "log-linear between grid points, 95 % interval from a bootstrap over seeds. δ as relative noise: per pair, σ = √δ over "
           f"a user's mean rate from its serving UAV ({res.mean_pair_rate:.2f} bit/s/Hz); on the reward, √(Mδ) over the slot's "
           f"sum rate ({res.bound:.0f}).", ""]
    for model in (PER_PAIR, REWARD):
        t = res.tol[model]
        out.append(f"- **{model}**: 1 %: {_delta(t[0.01])}; 5 %: {_delta(t[0.05])}.")
    out += [""] + [f"- {findings.floor([res.floor], res.R(res.allp), res.R((0, res.grid(m_)[-1], m_)), res.grid(m_)[-1], m_)}"
                   for m_ in (PER_PAIR, REWARD)]
    out += ["", "| noise model | δ | relative noise σ/rate | R | R − all-physical (paired) | twin reward bias per slot |",
            "| --- | --- | --- | --- | --- | --- |"]
    for model in (PER_PAIR, REWARD):
        for d in res.grid(model):
            p = (0, d, model)
            rel = relative_noise(d, res.mean_pair_rate) if model == PER_PAIR else relative_noise(d, res.bound, m)
            diff = paired(res.R(p), res.R(res.allp), resolve=False)
            out.append(f"| {model} | {d:g} | {float(rel):.3g} | {fmt_ci(res.R(p))} | {diff.mean:+.1f} ± {diff.half:.1f} | {fmt_ci(res.bias(p))} |")
    out += ["", "The twin's reward bias (twin reward − true sum rate over training, per slot):", ""]
    out += [f"- {findings.bias(model, res.grid(model), [res.bias((0, d, model)) for d in res.grid(model)])}" for model in (PER_PAIR, REWARD)]
    return out + [""]


def fig2(res: Results) -> list[str]:
    ds = list(dict.fromkeys((res.plan.paper_delta, res.d2)))
    out = ["## Fig 2: R against the number of virtual UAVs", "", "| K physical | " + " | ".join(f"δ = {d:g}" for d in ds) + " |",
           "| --- |" + " --- |" * len(ds)]
    for k in range(res.m, -1, -1):
        out.append(f"| {k} | " + " | ".join(fmt_ci(res.R((k, 0.0 if k == res.m else d, PER_PAIR))) for d in ds) + " |")
    return out + [""]


def cost(res: Results) -> list[str]:
    cal, mc, plan = res.calibration, res.mc, res.plan
    return ["## Training cost, measured and priced", "",
            f"Measured on MAVLink: K = 1 trained with its physical UAV in {cal['mavlink_worlds']} of {plan.n_envs} worlds at the "
            f"sweep's budget: {cal['training_traffic_bytes'] / 1000:.1f} kB of sync traffic and {cal['training_energy_j'] / 1000:.1f} kJ "
            f"over {cal['training_measured_uav_slots']} UAV-slots, so {1000 * mc.kbyte_per_uav_slot:.1f} B and "
            f"{1000 * mc.kjoule_per_uav_slot:.1f} J per physical UAV-slot (bring-up and homing included).", "",
            f"Priced: a transition with K physical UAVs stands for K UAV-slots of real flight, whichever world it came from, so "
            f"one physical UAV over a {plan.steps}-transition run is priced at {mc.kbyte_per_uav:.0f} kB and {mc.kjoule_per_uav:.0f} kJ "
            f"({cal['training_physical_uav_slots']} UAV-slots; {cal['training_physical_uav_slots'] / cal['training_measured_uav_slots']:.0f}× "
            "what was flown). The assumption: every world's physical UAVs would fly, talk and spend as the measured one did. "
            "Snapshot selection scores on the twin's own model and flies nothing.", ""]


def _check_words(p) -> str:
    if p.verdict == DISAGREES:
        return f"**measurably worse** ({p.mean:+.1f}, [{p.lo:.1f}, {p.hi:.1f}])"
    if p.verdict == UNRESOLVED and p.mean < 0:
        return f"not measurably worse ({p.mean:+.1f}, [{p.lo:.1f}, {p.hi:.1f}])"
    return "is the best measured" if p.mean == 0 else f"{p.mean:+.1f}, [{p.lo:.1f}, {p.hi:.1f}]"


def g_section(res: Results) -> list[str]:
    plan = res.plan
    out = ["## G, checked against what was measured", "",
           f"Surrogate P̂(K, δ) fitted to {res.sur.points} per-pair runs over δ {res.sur.delta_range[0]:g}–{res.sur.delta_range[1]:g}: "
           f"RMSE {res.sur.rmse:.1f}. G proposes (K, δ) from the surrogate, snapped to {plan.snap_per_decade} δ a decade; where the "
           f"surrogate cannot tell its top grid points apart (predicted U within its 95 % band of the best), up to "
           f"{plan.g_candidates} of them join the proposal as candidates, at most {plan.g_extra} new points are trained, and "
           "G's choice is the candidate with the best measured U. Each row checks G's choice and the surrogate's proposal "
           "against the best measured point of G's space (paired over seeds; measurably worse: the interval lies below 0). "
           "G's choice is judged under the same seeds that chose it, so its U is an optimistic estimate; the best other "
           "measured point is the bar it is held to in figs 5–6.", ""]
    worse = []
    for field in ("alpha", "beta"):
        out += [f"| {field} | G's choice | U | proposal (surrogate) | U | best measured point | U | G's choice − best | proposal − best "
                f"| all-physical | fixed twin (δ = {plan.paper_delta:g}) | oracle (predicted) |",
                "| --- |" + " --- |" * 11]
        for row in res.sweep(field)["rows"]:
            o = row["oracle"]
            if row["check"].verdict == DISAGREES:
                worse.append(f"{field} = {row['x']:g}")
            out.append(f"| {row['x']:g} | {_pt(row['g_point'])} | {fmt_ci(row['g'])} | {_pt(row['proposal'])} | {fmt_ci(row['g_proposal'])} | "
                       f"{_pt(row['best_point'])} | {fmt_ci(row['best'])} | {_check_words(row['check'])} | "
                       f"{_check_words(row['proposal_check'])} | {fmt_ci(row['all-physical'])} | {fmt_ci(row['fixed twin'])} | "
                       f"K = {o['k']}, δ = {o['delta']:.3g}: {o['utility']:.1f} |")
        out.append("")
    n = 2 * len(plan.factors)
    out.append(f"G's choice is measurably worse than a measured point of its space at {len(worse)} of {n} weights"
               + (f": {', '.join(worse)}." if worse else "."))
    return out + [""]


def price_section(res: Results) -> list[str]:
    be = res.break_even()
    p0, t = be["price"], be["transitions"]
    out = ["## The price at which a physical UAV pays", "",
           f"A physical UAV-slot's measured traffic and energy, at the scenario's weights, cost {1000 * p0:.4g} of U per 1,000 "
           f"UAV-slots ({p0 * t:.1f} per physical UAV over a {t}-transition run, beside ζ = {res.ref.zeta:g}). Scaling that price "
           "by one factor, with ζ as the scenario has it, G (at each K its best measured δ) would choose as below; the last "
           "column prices ζ with the rest, as the whole cost of a physical UAV over the run, and gives the cost below which K "
           "beats the best all-virtual twin.", "",
           "| K | best measured δ | U at the measured price | G chooses this K at prices (× the measured) | "
           "beats the best all-virtual twin below (× the measured, 95 % interval) | ... or, ζ priced with it, when a physical "
           f"UAV over the run costs below (now {be['per_uav_now']:.1f}) |", "| --- | --- | --- | --- | --- | --- |"]
    for r in be["rows"]:
        rng = "never" if not r["chosen"] else (f"{r['lo_factor']:.3g} to " + ("any" if math.isinf(r["hi_factor"]) else f"{r['hi_factor']:.3g}"))
        tie = r["tie_with_virtual"]
        tie = "—" if tie is None else (f"{tie[0] / p0:.3g} ({tie[1] / p0:.3g} to {tie[2] / p0:.3g})" if tie[0] > 0 else
                                       f"never: loses to all-virtual at any price ({tie[0] / p0:.3g})")
        whole = r.get("tie_per_uav")
        whole = "—" if whole is None else (f"{whole[0]:.1f} ({whole[1]:.1f} to {whole[2]:.1f})" if whole[0] > 0 else
                                           f"never: loses at any price ({whole[0]:.1f})")
        out.append(f"| {r['k']} | {r['delta']:g} | {r['u_at_price']:.1f} | {rng} | {tie} | {whole} |")
    now = findings.chosen_at_price(be)
    out += ["", f"At the measured price G's K is {now['k']}. The figure `fig7_break_even.png` draws G's K against the price.", ""]
    return out


def trade_off(res: Results) -> list[str]:
    c = res.choices[("alpha", 1.0)]
    o = c["oracle"]
    corner = findings.corner(c["point"][0], c["point"][1], res.m, res.sur.delta_range)
    tie = indistinct(res.sur, res.ref, res.mc)
    return ["## The default trade-off", "",
            f"With the scenario's weights G chooses {_pt(c['point'])} (proposed {_pt(c['proposal'])}); the oracle on the surrogate "
            f"picks K = {o['k']}, δ = {o['delta']:.3g} (predicted U {o['utility']:.1f}). G's choice "
            f"{'is at a corner of' if corner else 'is not at a corner of'} the (K, δ) range. Cannot be told apart from the best "
            "by the surrogate (predicted U within its 95 % interval of the best's): "
            + "; ".join(f"K = {t['k']}, δ {t['delta_min']:.3g}–{t['delta_max']:.3g}" for t in tie) + ".", "",
            "Figures (each CSV holds the per-seed values): " + ", ".join(f"`{f}.png`" for f in NAMES) + ".",
            "Runs with seeds and budgets: `runs.jsonl` and `measurements.json`; the fit: `surrogate.json`; G: `g.pt`.", ""]


def write_summary(out: Path, res: Results, seconds: float, ray_address: str | None, kept: int = 0) -> Path:
    where = "Ray at " + ray_address if ray_address else "a local process pool"
    lines = header(res, seconds, where, kept) + baseline(res) + claims(res) + tolerance(res) + fig2(res) + cost(res) \
        + g_section(res) + price_section(res) + trade_off(res)
    path = out / "summary.md"
    path.write_text("\n".join(lines))
    return path

