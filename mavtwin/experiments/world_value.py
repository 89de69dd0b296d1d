"""The paper's question asked again where it can be answered: is a physical UAV worth flying
when the twin's model of the radio world is wrong?

For a scenario whose physical UAVs report what they measure (``twin.physical_rates =
"reported"``), every K = 0 … M at the paper's δ is trained with the twin calibrating itself,
and K = 1 … M-1 again with calibration off, each under every seed of the plan, at the
plan's budget and at a fifth of it (convergence). Every R is judged in the true world.
Each question is one paired difference over the seeds, decided by ``stats.paired``:
- does K > 0 beat K = 0, and by how much per physical UAV?
- does calibration help, at each K?
- does learning from measurements beat the trajectory planner that plans on the twin's
  model (both judged in the truth), and from which K?
The runs go to the reproduce's ``runs.jsonl`` (kept as they finish, resumed), and the
tables to ``world.md``.
"""

from __future__ import annotations

import time
from dataclasses import replace
from pathlib import Path

import numpy as np

from mavtwin.envs.truth import world_baselines
from mavtwin.experiments.design import PER_PAIR, Plan
from mavtwin.experiments.measurements import Measurements
from mavtwin.experiments.stats import mean_ci, paired
from mavtwin.model.scenario import load
from mavtwin.model.trajectory_plan import Trajectory

CONVERGENCE = 5
"""The early budget is the plan's over this."""


def points(m: int, delta: float, main_only: bool = False) -> list[tuple]:
    """(K, δ, noise model, calibrate): K = 0 … M calibrating, K = 1 … M-1 not; only all-virtual
    and all-physical with ``main_only``. Those two come first."""
    if main_only:
        return [(0, delta, PER_PAIR, True), (m, 0.0, PER_PAIR, True)]
    on = [(k, 0.0 if k == m else delta, PER_PAIR, True) for k in (0, m, *range(1, m))]
    return on + [(k, delta, PER_PAIR, False) for k in range(1, m)]


def _ci(x) -> str:
    mu, h = mean_ci(np.asarray(x))
    return f"{mu:.1f} ± {h:.1f}" if np.isfinite(h) else f"{mu:.1f}"


def _pair(a, b, resolve: bool = True) -> str:
    p = paired(np.asarray(a), np.asarray(b), +1, resolve)
    return f"{p.mean:+.1f} [{p.lo:+.1f}, {p.hi:+.1f}] {p.verdict} (detectable {p.mde:.1f})"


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
    early = replace(plan, steps=max(plan.n_envs * slots, plan.steps // CONVERGENCE))
    runs = Measurements(out, plan, scenario, workers, ray_address, log)
    runs_early = Measurements(out, early, scenario, workers, ray_address, log)
    # both budgets of all-virtual and all-physical first, so a sweep stopped early has its main comparison whole
    by = runs.measure(pts[:2], f"world: K = 0 and K = {m}, {plan.steps} transitions")
    by_early = runs_early.measure(pts[:2], f"world: the same at {early.steps} transitions (convergence)")
    if len(pts) > 2:
        by.update(runs.measure(pts[2:], f"world: K = 1..{m - 1} calibrating and not, {plan.steps} transitions"))
        by_early.update(runs_early.measure(pts[2:], f"world: the same at {early.steps} transitions"))
    wb = world_baselines(sc)
    R = {p: np.array([r["sum_rate"] for r in rs]) for p, rs in by.items()}
    R0 = R[pts[0]]
    planner = wb["measured"][Trajectory.name] / slots
    heur = wb["measured"]["heuristic"] / slots
    lines = [
        f"# The world experiment: scenario `{sc.name}`", "",
        f"{sum(len(v) for v in by.values()) + sum(len(v) for v in by_early.values())} training runs: "
        + (f"K = 0 at δ = {plan.paper_delta:g} and K = {m} (all-virtual and all-physical only), " if main_only else
           f"K = 0..{m} at δ = {plan.paper_delta:g} (per-pair noise on the virtual UAVs) with the twin calibrating, "
           f"K = 1..{m - 1} with calibration off, ") + f"seeds {list(plan.seeds)}, at {plan.steps} and {early.steps} transitions over {plan.n_envs} batched worlds"
        f"{f', preset {plan.preset}' if plan.preset else ', the tuned DQN'}; physical UAVs in-process, measuring the true "
        f"world. Ran in {time.perf_counter() - t0:.0f} s"
        f"{f' ({runs.kept} runs kept from an earlier invocation)' if runs.kept else ''}. R is the trained greedy policy's "
        "average per-slot sum rate, judged in the true world. Each difference is paired over the seeds: mean [95 % interval] "
        "and verdict for the claim that it is positive.", "",
        f"The world: static bound {wb['bound_return'] / slots:.1f} per slot; fly-to-placement heuristic {heur:.1f} as measured "
        f"({wb['planned']['heuristic'] / slots:.1f} as planned on the model); trajectory planner on the twin's model "
        f"{planner:.1f} as measured, on the truth (an oracle) {wb['trajectory_on_truth'] / slots:.1f}: knowing the truth is "
        f"worth {100 * wb['value_of_truth']:.2f} % to it.", "",
        "## Is a physical UAV worth flying?", "",
        f"| K | R at {plan.steps} | vs K = 0 at {plan.steps} | per physical UAV | R at {early.steps} | vs K = 0 at {early.steps} | "
        f"vs the heuristic as measured ({heur:.1f}) | vs the planner on the model ({planner:.1f}) | the twin's δ (residual variance) |",
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    E = {p: np.array([r["sum_rate"] for r in rs]) for p, rs in by_early.items()}
    for p in sorted(pts[:m + 1]):
        k = p[0]
        vs0 = _pair(R[p], R0, plan.resolve) if k else "—"
        vs0_early = _pair(E[p], E[pts[0]], plan.resolve) if k else "—"
        per = f"{(R[p] - R0).mean() / k:+.1f}" if k else "—"
        res = [r.get("twin_residual_var") for r in by[p]]
        res = f"{np.mean(res):.2f}" if res and all(v is not None for v in res) else "—"
        vs = " | ".join("{:+.1f} ± {:.1f}".format(*mean_ci(R[p] - ref)) for ref in (heur, planner))
        lines.append(f"| {k} | {_ci(R[p])} | {vs0} | {per} | {_ci(E[p])} | {vs0_early} | {vs} | {res} |")
    lines += ["", "## Does calibration help?", ""]
    if main_only:
        lines.append("Not measured: only all-virtual and all-physical were trained (`--only world-main`).")
    else:
        lines += ["| K | R calibrating | R not | calibrating - not | twin's δ calibrating | twin's δ not |", "| --- | --- | --- | --- | --- | --- |"]
    for k in range(1, 1 if main_only else m):
        on, off = (k, plan.paper_delta, PER_PAIR, True), (k, plan.paper_delta, PER_PAIR, False)
        v_on = np.mean([r.get("twin_residual_var", np.nan) for r in by[on]])
        v_off = np.mean([r.get("twin_residual_var", np.nan) for r in by[off]])
        lines.append(f"| {k} | {_ci(R[on])} | {_ci(R[off])} | {_pair(R[on], R[off], plan.resolve)} | {v_on:.2f} | {v_off:.2f} |")
    beats = [p[0] for p in sorted(pts[:m + 1]) if paired(R[p], np.full_like(R[p], planner), +1, plan.resolve).verdict == "agrees"]
    lines += ["", "## Learning from measurements against planning on a wrong model", "",
              (f"The DQN beats the trajectory planner that plans on the twin's model (both judged in the truth) from K = {min(beats)} "
               f"on (K = {', '.join(map(str, beats))})." if beats else
               "At no K does the DQN beat the trajectory planner that plans on the twin's model (both judged in the truth) at this "
               "budget."), ""]
    path = out / "world.md"
    path.write_text("\n".join(lines))
    log(f"world experiment: {path}")
    return path
