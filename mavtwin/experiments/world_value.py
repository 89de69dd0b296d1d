"""The paper's question asked again where it can be answered: is a physical UAV worth flying
when the twin's model of the radio world is wrong?

For a scenario whose physical UAVs report what they measure (``twin.physical_rates =
"reported"``), every K = 0 … M at the paper's δ is trained with the twin calibrating itself,
and K = 1 … M-1 again with calibration off, each under every seed of the plan. Every R is
judged in the true world, and so is every run's learning curve: convergence is read off
those curves (R at a fifth of the budget, in the same runs), not from runs of their own.
Each question is one paired difference over the seeds, decided by ``stats.paired``:
- does K > 0 beat K = 0, and by how much per physical UAV?
- does calibration help, at each K?
- does learning from measurements beat the heuristic and the trajectory planner that plan
  on the twin's model (all judged in the truth), and from which K?
The runs go to the reproduce's ``runs.jsonl`` (kept as they finish, resumed), the tables to
``world.md`` and the learning curves to ``world_convergence.png`` (one basis: the truth).
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from mavtwin.experiments import findings
from mavtwin.experiments.design import PER_PAIR, Plan
from mavtwin.experiments.measurements import Measurements
from mavtwin.experiments.stats import AGREES, fmt_ci, mean_ci, paired
from mavtwin.model.scenario import load
from mavtwin.model.trajectory_plan import Trajectory
from mavtwin.oracle.truth import random_headings, world_baselines
from mavtwin.plots import figure, legend_outside, save
from mavtwin.run.provenance import line as made_by

CONVERGENCE = 5
"""Convergence is R at the budget over this, read off the learning curves."""


def points(m: int, delta: float, main_only: bool = False) -> list[tuple]:
    """(K, δ, noise model, calibrate): K = 0 … M calibrating, K = 1 … M-1 not; only all-virtual
    and all-physical with ``main_only``. Those two come first."""
    if main_only:
        return [(0, delta, PER_PAIR, True), (m, 0.0, PER_PAIR, True)]
    on = [(k, 0.0 if k == m else delta, PER_PAIR, True) for k in (0, m, *range(1, m))]
    return on + [(k, delta, PER_PAIR, False) for k in range(1, m)]


def at_step(run: dict, step: int) -> tuple[int, float]:
    """The learning curve's first point at or past ``step``: (its step, R)."""
    i = next((i for i, s in enumerate(run["curve_steps"]) if s >= step), len(run["curve_steps"]) - 1)
    return int(run["curve_steps"][i]), float(run["curve"][i])



def _pair(a, b, resolve: bool = True) -> str:
    p = paired(np.asarray(a), np.asarray(b), +1, resolve)
    return f"{p.mean:+.1f} [{p.lo:+.1f}, {p.hi:+.1f}] {p.verdict} (detectable {p.mde:.1f})"


def convergence_figure(out: Path, by: dict, m: int, refs: dict[str, float], title: str) -> Path:
    """Every calibrating K's learning curve in the truth: mean over seeds, 95 % band."""
    from mavtwin.experiments.stats import half_width

    fig, ax = figure(8, 4.5)
    for p in sorted(q for q in by if q[3]):
        runs = by[p]
        n = min(len(r["curve"]) for r in runs)
        x, y = np.asarray(runs[0]["curve_steps"][:n]), np.array([r["curve"][:n] for r in runs])
        line, = ax.plot(x, y.mean(0), label=f"K = {p[0]}" + (" (all-physical)" if p[0] == m else " (all-virtual)" if p[0] == 0 else ""))
        if len(y) > 1:
            h = half_width(y)
            ax.fill_between(x, y.mean(0) - h, y.mean(0) + h, color=line.get_color(), alpha=0.2, lw=0)
    for (name, v), ls in zip(refs.items(), ("--", ":", "-.")):
        ax.axhline(v, ls=ls, lw=1, color="k" if ls == "--" else "0.4", label=name)
    ax.set_xlabel("transitions")
    ax.set_ylabel("greedy policy's R in the true world (per slot)")
    ax.set_title(title, fontsize=9)
    legend_outside(ax)
    return save(fig, out / "world_convergence.png")


def _worth_table(by, pts, m, plan, heur, planner, early) -> list[str]:
    R = {p: np.array([r["sum_rate"] for r in rs]) for p, rs in by.items()}
    E = {p: np.array([at_step(r, early)[1] for r in rs]) for p, rs in by.items()}
    early = at_step(by[pts[0]][0], early)[0]  # the step the curves were read at (one period for every run)
    R0, E0 = R[pts[0]], E[pts[0]]
    out = [f"| K | R at {plan.steps} | vs K = 0 | per physical UAV | R at {early} (curve) | vs K = 0 at {early} | "
           f"vs the heuristic as measured ({heur:.1f}) | vs the planner on the model ({planner:.1f}) | the twin's δ (residual variance) |",
           "| --- |" + " --- |" * 8]
    for p in sorted(pts[:m + 1]):
        k = p[0]
        res = [r.get("twin_residual_var") for r in by[p]]
        res = f"{np.mean(res):.2f}" if res and all(v is not None for v in res) else "—"
        vs = " | ".join("{:+.1f} ± {:.1f}".format(*mean_ci(R[p] - ref)) for ref in (heur, planner))
        out.append(f"| {k} | {fmt_ci(R[p])} | {_pair(R[p], R0, plan.resolve) if k else '—'} | "
                   f"{f'{(R[p] - R0).mean() / k:+.1f}' if k else '—'} | {fmt_ci(E[p])} | {_pair(E[p], E0, plan.resolve) if k else '—'} | "
                   f"{vs} | {res} |")
    return out


def _calibration_table(by, m, plan, main_only: bool) -> list[str]:
    if main_only:
        return ["Not measured: only all-virtual and all-physical were trained (`--only world-main`)."]
    out = ["| K | R calibrating | R not | calibrating - not | twin's δ calibrating | twin's δ not |", "| --- |" + " --- |" * 5]
    for k in range(1, m):
        on, off = (k, plan.paper_delta, PER_PAIR, True), (k, plan.paper_delta, PER_PAIR, False)
        R_on, R_off = (np.array([r["sum_rate"] for r in by[p]]) for p in (on, off))
        v_on, v_off = (np.mean([r.get("twin_residual_var", np.nan) for r in by[p]]) for p in (on, off))
        out.append(f"| {k} | {fmt_ci(R_on)} | {fmt_ci(R_off)} | {_pair(R_on, R_off, plan.resolve)} | {v_on:.2f} | {v_off:.2f} |")
    return out


def _beats(by, pts, m, ref: float, resolve: bool) -> list[int]:
    return [p[0] for p in sorted(pts[:m + 1])
            if paired(np.array([r["sum_rate"] for r in by[p]]), np.full(len(by[p]), ref), +1, resolve).verdict == AGREES]


def world_experiment(out: str | Path, scenario: str, plan: Plan, workers: int | None = None, ray_address: str | None = None,
                     log=print, main_only: bool = False) -> Path:
    t0 = time.perf_counter()
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    sc = load(scenario)
    if sc.twin.physical_rates != "reported":
        from mavtwin.errors import ConfigError

        raise ConfigError(f"scenario {sc.name}: its physical UAVs report no rates (twin.physical_rates = 'model'), so they "
                          "know nothing the twin does not: the world experiment needs a scenario with a [world]")
    m, slots = sc.uavs.count, sc.episode.slots
    pts = points(m, plan.paper_delta, main_only)
    early = max(plan.n_envs * slots, plan.steps // CONVERGENCE)
    runs = Measurements(out, plan, scenario, workers, ray_address, log)
    by = runs.measure(pts[:2], f"world: K = 0 and K = {m}, {plan.steps} transitions")  # the main comparison whole first
    if len(pts) > 2:
        by.update(runs.measure(pts[2:], f"world: K = 1..{m - 1} calibrating and not, {plan.steps} transitions"))
    wb = world_baselines(sc)
    planner, heur = wb["measured"][Trajectory.name] / slots, wb["measured"]["heuristic"] / slots
    floor = float(random_headings(sc).mean())
    allp = np.array([r["sum_rate"] for r in by[pts[1]]])
    lines = [
        f"# The world experiment: scenario `{sc.name}`", "", made_by(), "",
        f"{sum(len(v) for v in by.values())} training runs: "
        + (f"K = 0 at δ = {plan.paper_delta:g} and K = {m} (all-virtual and all-physical only), " if main_only else
           f"K = 0..{m} at δ = {plan.paper_delta:g} (per-pair noise on the virtual UAVs) with the twin calibrating, "
           f"K = 1..{m - 1} with calibration off, ") + f"seeds {list(plan.seeds)}, {plan.steps} transitions over {plan.n_envs} "
        f"batched worlds, preset `{plan.preset or 'tuned'}`; physical UAVs in-process, measuring the true world. Ran in "
        f"{time.perf_counter() - t0:.0f} s" + (f" ({runs.kept} runs kept from an earlier invocation)" if runs.kept else "")
        + ". R is the trained greedy policy's average per-slot sum rate, judged in the true world; R at a fifth of the "
        "budget is the same runs' learning curve there, at its first point past it. Each difference is paired over the seeds: mean [95 % interval] "
        "and verdict for the claim that it is positive.", "",
        f"The world: static bound {wb['bound_return'] / slots:.1f} per slot; random headings {floor:.1f}; fly-to-placement heuristic "
        f"{heur:.1f} as measured ({wb['planned']['heuristic'] / slots:.1f} as planned on the model); trajectory planner on the "
        f"twin's model {planner:.1f} as measured, on the truth (an oracle) {wb['trajectory_on_truth'] / slots:.1f}: knowing the "
        f"truth is worth {100 * wb['value_of_truth']:.2f} % to it.", "",
        findings.past_heuristic(allp, heur, plan.seeds)[1], "",
        "## Is a physical UAV worth flying?", "", *_worth_table(by, pts, m, plan, heur, planner, early), "",
        "![learning curves in the true world](world_convergence.png)", "",
        "## Does calibration help?", "", *_calibration_table(by, m, plan, main_only), ""]
    lines += ["## Learning from measurements against planning on a wrong model", ""]
    for name, ref in (("fly-to-placement heuristic", heur), ("trajectory planner that plans on the twin's model", planner)):
        beats = _beats(by, pts, m, ref, plan.resolve)
        lines.append(f"- The DQN beats the {name} (both judged in the truth) at K = {', '.join(map(str, beats))}." if beats else
                     f"- At no K does the DQN beat the {name} (both judged in the truth) by an interval that excludes 0.")
    lines.append("")
    convergence_figure(out, by, m, {"static bound": wb["bound_return"] / slots, "heuristic (as measured)": heur,
                                    "random headings": floor},
                       f"{sc.name}: learning curves in the true world ({len(plan.seeds)} seeds, 95 % bands)")
    path = out / "world.md"
    path.write_text("\n".join(lines))
    log(f"world experiment: {path}")
    return path
