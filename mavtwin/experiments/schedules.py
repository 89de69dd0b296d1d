"""Fly to learn the world, then train on the twin: K schedules against a constant K.

For a scenario whose physical UAVs report what they measure, all-virtual (K = 0 at the paper's
δ) and all-physical (K = M) are trained beside schedules that fly all M physical for the first
share f of the run and none after (``M@0,0@f``), with the twin calibrating and again with
calibration off, each under every seed of the plan. The question, one paired difference over
the seeds each: how much of all-physical's gain in R does a schedule keep, at what share of
its physical UAV-slots, and below what price of a UAV-slot does it beat all-virtual in U?
The runs go to the reproduce's ``runs.jsonl`` (the constant-K ones are the world
experiment's own, kept), the tables to ``schedules.md``, the curves to
``schedules_convergence.png``. Every sentence is computed from the runs.
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from mavtwin.experiments.break_even import tie_price
from mavtwin.experiments.design import PER_PAIR, Plan
from mavtwin.experiments.measurements import Measurements
from mavtwin.experiments.stats import AGREES, fmt_ci, paired
from mavtwin.model.costs import MeasuredCosts, Weights, terms
from mavtwin.model.scenario import load
from mavtwin.plots import figure, legend_outside, save
from mavtwin.run.provenance import line as made_by

FRACTIONS = (0.05, 0.10, 0.25, 0.50)
"""The shares of the run flown with every UAV physical."""


def schedule_text(m: int, f: float) -> str:
    return f"{m}@0,0@{100 * f:g}%"


def points(m: int, delta: float, fractions=FRACTIONS, calibrates=(True, False)) -> list[tuple]:
    """All-virtual and all-physical (the world experiment's points), then each schedule
    calibrating, then not."""
    return [(0, delta, PER_PAIR, True), (m, 0.0, PER_PAIR, True)] + [
        (m, delta, PER_PAIR, cal, schedule_text(m, f)) for cal in calibrates for f in fractions]


def label(p: tuple, m: int) -> str:
    if len(p) < 5:
        return "all-virtual" if p[0] == 0 else "all-physical"
    return f"{p[4]}" + ("" if p[3] else ", calibration off")


def uav_slots(run: dict) -> float:
    """The physical UAV-slots a run flew (a constant K's: K per transition)."""
    return float(run.get("physical_uav_slots", run["physical"] * run["steps"]))


def a_terms(w: np.ndarray, R: np.ndarray, p: tuple, m: int) -> np.ndarray:
    """eta R - (the twin's cost wherever a UAV was virtual) - zeta K_max, per seed: U before the
    price of its UAV-slots. A schedule keeps a twin (its UAVs become virtual), so it pays α e^(βδ)."""
    k, d = p[0], p[1]
    perf, twin, phys, _, _ = terms(w, R, k, d, 0.0, 0.0, m)
    if len(p) >= 5:
        twin = w[1] * np.exp(w[2] * d)
    return np.asarray(perf - twin - phys, dtype=float)


def _tie(tie: tuple | None, price: float) -> str:
    """A break-even price per UAV-slot as a factor of the measured one, with its interval."""
    if tie is None:
        return "—"
    f = [v / price for v in tie] if price else [float("nan")] * 3
    if tie[2] < 0:
        return f"never: loses to all-virtual at any price ({f[0]:.3g}×)"
    return f"{f[0]:.3g}× the measured ({f[1]:.3g}× to {f[2]:.3g}×)"


def pair(q) -> str:
    return f"{q.mean:+.1f} [{q.lo:+.1f}, {q.hi:+.1f}] {q.verdict}"


def _table(by, pts, m, plan, w, price) -> tuple[list[str], dict]:
    R = {p: np.array([r["sum_rate"] for r in by[p]]) for p in pts}
    S = {p: float(np.mean([uav_slots(r) for r in by[p]])) for p in pts}
    a = {p: a_terms(w, R[p], p, m) for p in pts}
    virt, allp = pts[0], pts[1]
    gain = R[allp].mean() - R[virt].mean()
    out = ["| training | R | vs all-virtual (paired) | vs all-physical (paired) | share of all-physical's gain | "
           "physical UAV-slots | of all-physical's | U at the measured price | beats all-virtual below (× the measured price per UAV-slot, 95 % interval) | "
           "... or, ζ priced with it, when a physical UAV over the run costs below |",
           "| --- |" + " --- |" * 9]
    rows = {}
    for p in pts:
        u = a[p] - S[p] * price
        tie = tie_price(a[p], a[virt], S[p]) if S[p] else None
        whole = tie_price(a[p] + w[3] * p[0], a[virt], p[0]) if p[0] else None  # ζ priced with the flight: per physical UAV
        share = (R[p].mean() - R[virt].mean()) / gain if gain > 0 else float("nan")  # no gain: none to keep
        rows[p] = {"share": share, "slots": S[p] / S[allp], "vs_allp": paired(R[p], R[allp], +1, plan.resolve),
                   "vs_virt": paired(R[p], R[virt], +1, plan.resolve), "tie": tie}
        out.append(f"| {label(p, m)} | {fmt_ci(R[p])} | {pair(rows[p]['vs_virt']) if p != virt else '—'} | "
                   f"{pair(rows[p]['vs_allp']) if p != allp else '—'} | {f'{100 * share:.0f} %' if np.isfinite(share) else '—'} | {S[p]:.0f} | "
                   f"{100 * S[p] / S[allp]:.1f} % | {fmt_ci(u)} | {_tie(tie, price)} | "
                   + (f"{whole[0]:.1f} ({whole[1]:.1f} to {whole[2]:.1f}) |" if whole else "— |"))
    return out, rows


def _hypothesis(rows, pts, m, plan: Plan) -> str:
    """The issue's hypothesis, said from the runs: a tenth of the run flown keeps most of the gain."""
    tenth = next((p for p in pts if len(p) >= 5 and p[3] and p[4] == schedule_text(m, 0.10)), None)
    if tenth is None:
        return "The 10 % schedule was not trained, so the hypothesis (a tenth of the run flown keeps most of the gain) is not tested."
    if not plan.resolve:
        return "A smoke test: no verdict on the hypothesis (a tenth of the run flown keeps most of the gain)."
    allp = rows[pts[1]]["vs_virt"]
    if allp.verdict != AGREES:
        return (f"All-physical does not beat all-virtual here ({allp.mean:+.1f} [{allp.lo:+.1f}, {allp.hi:+.1f}] per slot, "
                f"{allp.verdict}): there is no gain for a schedule to keep, so the hypothesis is not tested.")
    r = rows[tenth]
    most = r["share"] > 0.5 and r["vs_virt"].verdict == AGREES
    return (f"Flying all {m} physical UAVs for the first 10 % of the run kept {100 * r['share']:.0f} % of all-physical's gain in R "
            f"at {100 * r['slots']:.1f} % of its physical UAV-slots: the hypothesis (most of the gain at about a tenth of the "
            f"price) {'holds' if most else 'does not hold'} here"
            + ("." if most else " (it needs a share above 50 % and a gain over all-virtual whose interval excludes 0)."))


def g_choice(runs: Measurements, m: int, w: np.ndarray, mc: MeasuredCosts, plan: Plan) -> list[str]:
    """G's measured-and-checked rule over two spaces, at the scenario's weights: the best
    measured U among the constant-K points (per-pair noise) every seed of the plan has, and
    among those and the schedules; the second checked against the first, paired."""
    price = w[4] * mc.kbyte_per_uav_slot + w[5] * mc.kjoule_per_uav_slot
    done = runs.complete()
    pts = [p for p in done if p[2] == PER_PAIR]
    by = runs.measure(pts, "G's spaces: every complete point, nothing to train")
    U = {p: a_terms(w, np.array([r["sum_rate"] for r in by[p]]), p, m) - np.mean([uav_slots(r) for r in by[p]]) * price
         for p in pts}
    const = [p for p in pts if len(p) < 5]
    if not const:
        return ["No constant-K point is measured under every seed: G's choice is not compared."]
    best_c = max(const, key=lambda p: U[p].mean())
    best = max(pts, key=lambda p: U[p].mean())
    name = lambda p: f"`{p[4]}`" + ("" if p[3] else " (calibration off)") if len(p) >= 5 else f"K = {p[0]}, δ = {p[1]:g}"  # noqa: E731
    out = [f"Without schedules G's best measured point is {name(best_c)} (U {fmt_ci(U[best_c])}, of {len(const)} constant points "
           f"measured under every seed)."]
    if best == best_c:
        return out + [f"With the {len(pts) - len(const)} schedules it stays there: no schedule measures a higher U."]
    d = paired(U[best], U[best_c], +1, plan.resolve)
    return out + [f"With schedules it is {name(best)} (U {fmt_ci(U[best])}): {d.mean:+.1f} [{d.lo:+.1f}, {d.hi:+.1f}] over it, "
                  f"paired, {d.verdict}."]


def _no_world(rows, pts, m, plan: Plan) -> str:
    """Where the physical UAVs report nothing the twin does not know (no ``[world]``), a schedule
    has nothing to teach the twin: whether its R moved, said from the paired intervals."""
    if not plan.resolve:
        return "A smoke test: no verdict on whether the schedules change R here."
    moved = [(label(p, m), k, rows[p][k]) for p in pts if len(p) >= 5 for k in ("vs_virt", "vs_allp")
             if not rows[p][k].lo <= 0.0 <= rows[p][k].hi]
    head = ("This scenario's physical UAVs report nothing the twin does not know (no `[world]`): there is nothing to "
            "calibrate, so a schedule should change nothing.")
    if not moved:
        big = max((abs(rows[p][k].mean), rows[p][k].mde) for p in pts if len(p) >= 5 for k in ("vs_virt", "vs_allp"))
        return (f"{head} Measured: no schedule's R differs from all-virtual's or all-physical's (every paired interval "
                f"includes 0; the largest difference is {big[0]:.1f} per slot, where these seeds detect {big[1]:.1f}).")
    said = "; ".join(f"`{n}` {'vs all-virtual' if k == 'vs_virt' else 'vs all-physical'} {pair(q)}" for n, k, q in moved)
    return f"{head} Measured: {len(moved)} paired difference(s) exclude 0: {said}."


def _shortest(rows, pts, plan: Plan) -> str:
    """The shortest calibrating schedule that keeps most (over half) of the gain, measurably over all-virtual."""
    if not plan.resolve:
        return ""
    keep = [p for p in pts if len(p) >= 5 and p[3] and rows[p]["share"] > 0.5 and rows[p]["vs_virt"].verdict == AGREES]
    if not keep:
        return "No schedule of the sweep keeps most of the gain (over half, measurably above all-virtual)."
    p = min(keep, key=lambda q: rows[q]["slots"])
    return (f"The shortest schedule that keeps most of it is `{p[4]}`: {100 * rows[p]['share']:.0f} % of the gain at "
            f"{100 * rows[p]['slots']:.1f} % of all-physical's UAV-slots.")


def _calibration_lines(rows, pts, by, plan) -> list[str]:
    out = []
    for p in (q for q in pts if len(q) >= 5 and q[3]):
        off = (p[0], p[1], p[2], False, p[4])
        if off in by:
            d = paired(np.array([r["sum_rate"] for r in by[p]]), np.array([r["sum_rate"] for r in by[off]]), +1, plan.resolve)
            out.append(f"- `{p[4]}`: calibrating − not {d.mean:+.1f} [{d.lo:+.1f}, {d.hi:+.1f}] per slot, {d.verdict}.")
    return out


def _figure(out: Path, by, pts, m, title: str) -> Path:
    fig, ax = figure(8, 4.5)
    for p in (q for q in pts if len(q) < 5 or q[3]):
        runs = by[p]
        n = min(len(r["curve"]) for r in runs)
        ax.plot(runs[0]["curve_steps"][:n], np.mean([r["curve"][:n] for r in runs], axis=0), label=label(p, m))
    ax.set_xlabel("transitions")
    ax.set_ylabel("greedy policy's R in the true world (per slot)")
    ax.set_title(title, fontsize=9)
    legend_outside(ax)
    return save(fig, out / "schedules_convergence.png")


def schedule_experiment(out: str | Path, scenario: str, plan: Plan, mc: MeasuredCosts, workers: int | None = None,
                        ray_address: str | None = None, log=print, fractions=FRACTIONS) -> Path:
    t0 = time.perf_counter()
    out, sc = Path(out), load(scenario)
    out.mkdir(parents=True, exist_ok=True)
    reported = sc.twin.physical_rates == "reported"
    if not reported:  # no calibrator runs, so calibration off would repeat every run to the bit
        log(f"scenario {sc.name}: its physical UAVs report nothing the twin does not know; schedules are trained all the same, "
            "calibration off is not (it would be the same runs)")
    m = sc.uavs.count
    pts = points(m, plan.paper_delta, fractions, (True, False) if reported else (True,))
    runs = Measurements(out, plan, scenario, workers, ray_address, log)
    by = runs.measure(pts, f"schedules: all-virtual, all-physical and {len(pts) - 2} schedules, {plan.steps} transitions")
    w = Weights.of(sc.costs)
    price = w.per_kbyte * mc.kbyte_per_uav_slot + w.per_kjoule * mc.kjoule_per_uav_slot
    table, rows = _table(by, pts, m, plan, w.array(), price)
    lines = [f"# K schedules: scenario `{sc.name}`", "", made_by(), "",
             f"{sum(len(v) for v in by.values())} training runs, seeds {list(plan.seeds)}, {plan.steps} transitions over "
             f"{plan.n_envs} batched worlds, preset `{plan.preset or 'tuned'}`; virtual UAVs at δ = {plan.paper_delta:g}. "
             f"A schedule `{m}@0,0@f` flies all {m} UAVs physical for the first share f of the run, then trains on the twin "
             f"alone. R is judged in the physical space; each difference is paired over the seeds: mean [95 % interval] and "
             f"verdict for the claim that it is positive. U is at the scenario's weights with a physical UAV-slot priced as "
             f"measured on MAVLink ({price:.4g}); a schedule pays the twin's cost and ζ for its {m} airframes. The last column "
             f"prices ζ with the flight, as the whole cost of a physical UAV over the run (now ζ = {w.zeta:g} plus its share of "
             f"the flight). Ran in "
             f"{time.perf_counter() - t0:.0f} s" + (f" ({runs.kept} runs kept)" if runs.kept else "") + ".", "",
             " ".join(x for x in (_hypothesis(rows, pts, m, plan), _shortest(rows, pts, plan)) if x), "",
             *([_no_world(rows, pts, m, plan), ""] if sc.twin.physical_rates != "reported" else []), *table, "", "![learning curves](schedules_convergence.png)", "",
             "## Is the gain the calibration's?", "", *(_calibration_lines(rows, pts, by, plan) or [
                 "Not measured." if reported else "Nothing to calibrate here: the twin runs no calibration where the physical UAVs "
                 "report nothing it does not know, so the runs with calibration off would be these runs again."]), "",
             "## G's choice, with schedules and without", "", *g_choice(runs, m, w.array(), mc, plan), ""]
    _figure(out, by, pts, m, f"{sc.name}: learning curves in the physical space, mean over {len(plan.seeds)} seeds")
    path = out / "schedules.md"
    path.write_text("\n".join(lines))
    log(f"schedules experiment: {path}")
    return path
