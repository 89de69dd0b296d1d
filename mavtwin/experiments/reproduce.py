"""``mavtwin reproduce``: the paper's five experiments, the surrogate, G and the oracle.

One sweep of training runs over a design of (K, δ) points and seeds feeds everything:
figures 2-4 plot the runs themselves; the surrogate is fitted to them; G and the oracle
choose from the surrogate for figures 5-6. The measured costs per physical UAV come from a
MAVLink training run (K = 1, the sweep's budget) made first.
"""

from __future__ import annotations

import json
import time
from dataclasses import asdict, dataclass, replace
from pathlib import Path

import numpy as np
import torch

from mavtwin.experiments import figures
from mavtwin.experiments.stats import mean_ci
from mavtwin.experiments.summary import write_summary
from mavtwin.experiments.sweep import RunSpec, run_all
from mavtwin.model.baselines import best_placement, heuristic_return
from mavtwin.model.costs import MeasuredCosts, Weights, planned_utility
from mavtwin.model.scenario import load
from mavtwin.planner.g_net import train_g
from mavtwin.planner.oracle import grid_best
from mavtwin.planner.surrogate import fit


@dataclass(frozen=True)
class Plan:
    steps: int
    """Transitions per training run."""
    seeds: tuple[int, ...]
    n_envs: int
    deltas: tuple[float, ...] = (0.2, 0.8, 3.2, 12.8)
    """The noise sweep (a log scale wide enough to show the effect)."""
    fixed_twin_delta: float = 0.9
    """Figures 5-6's fixed twin: M virtual UAVs at this δ."""


QUICK = Plan(steps=25_600, seeds=(0, 1), n_envs=64)
FULL = Plan(steps=500_000, seeds=(0, 1, 2), n_envs=128)


def design(m: int, plan: Plan) -> list[tuple[int, float]]:
    """All-physical, every K < M at every δ, and the fixed twin."""
    pts = [(m, 0.0)] + [(k, d) for k in range(m) for d in plan.deltas] + [(0, plan.fixed_twin_delta)]
    return list(dict.fromkeys(pts))


def calibrate(scenario: str, plan: Plan) -> MeasuredCosts:
    """Train K = 1 with its physical UAV on MAVLink at the sweep's budget; what it cost."""
    import tempfile

    from mavtwin.agent.dqn import DQNConfig, train

    with tempfile.TemporaryDirectory() as d:
        cfg = DQNConfig(scenario=scenario, physical=1, delta=0.8, seed=0, steps=plan.steps, n_envs=plan.n_envs,
                        mavlink_worlds=1, select_every=0)
        train(cfg, run_dir=d)
        res = json.loads((Path(d) / "result.json").read_text())
    return MeasuredCosts(res["training_traffic_bytes"] / 1000.0, res["training_energy_j"] / 1000.0)


def _label(k: int, d: float, m: int) -> str:
    return "all-physical" if k == m else f"K={k} ({m - k} virtual), delta={d:g}"


def reproduce(out: str | Path, quick: bool = False, workers: int | None = None, ray_address: str | None = None,
              scenario: str = "paper", plan: Plan | None = None, log=print) -> Path:
    t0 = time.perf_counter()
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    sc = load(scenario)
    m = sc.uavs.count
    plan = plan or (QUICK if quick else FULL)
    points = design(m, plan)
    specs = [RunSpec(k, d, s, plan.steps, plan.n_envs, scenario) for k, d in points for s in plan.seeds]
    log(f"reproduce: {len(points)} (K, delta) points x {len(plan.seeds)} seeds = {len(specs)} runs of {plan.steps} transitions")
    mc = calibrate(scenario, plan)
    log(f"measured per physical UAV over one training run: {mc.kbyte_per_uav:.1f} kB, {mc.kjoule_per_uav:.1f} kJ")
    runs = run_all(specs, workers, ray_address, progress=lambda i, n: log(f"  run {i}/{n}") if i % max(1, n // 10) == 0 or i == n else None)
    (out / "measurements.json").write_text(json.dumps({"scenario": scenario, "plan": asdict(plan), "measured_costs": asdict(mc), "runs": runs}) + "\n")

    sur = fit(m, [r["physical"] for r in runs], [r["delta"] for r in runs], [r["sum_rate"] for r in runs])
    sur.save(out / "surrogate.json")
    ref = Weights.of(sc.costs)
    g = train_g(sur, ref, mc)
    torch.save({"state": g.state_dict(), "ref": asdict(ref), "measured_costs": asdict(mc)}, out / "g.pt")

    by = {p: [r for r in runs if (r["physical"], r["delta"]) == p] for p in points}
    bound = best_placement(sc).sum_rate
    heur = heuristic_return(sc) / sc.episode.slots
    refs = {"static-placement bound": bound, "fly-to-placement heuristic": heur}
    files = []
    allp = (m, 0.0)
    files += figures.curves(out, "fig2_virtual_uavs", "Fig 2: convergence vs number of virtual UAVs (delta = 0.8)",
                            {_label(*p, m): [r["curve"] for r in by[p]] for p in [allp] + [(m - j, 0.8) for j in range(1, m + 1)]}, refs)
    files += figures.curves(out, "fig3_noise", f"Fig 3: convergence vs twin noise ({m} virtual UAVs)",
                            {_label(*p, m): [r["curve"] for r in by[p]] for p in [allp] + [(0, d) for d in plan.deltas]}, refs)

    def u_runs(p, w: Weights) -> list[float]:
        return [float(planned_utility(w.array(), r["sum_rate"], p[0], p[1], mc, m)) for r in by[p]]

    bar_pts = [allp] + [(0, d) for d in plan.deltas] + [(k, 0.8) for k in range(1, m)]
    util = {p: mean_ci(u_runs(p, ref)) for p in bar_pts}
    files += figures.bars(out, "fig4_utility", "Fig 4: network utility, all-physical vs twins", [(_label(*p, m), *util[p]) for p in bar_pts])

    fixed = (0, plan.fixed_twin_delta)
    sweeps = {}
    for name, field, factors in (("fig5_alpha", "alpha", np.geomspace(0.25, 4, 9)), ("fig6_beta", "beta", np.geomspace(0.25, 4, 9))):
        xs, rows = [], {"all-physical (measured)": [], f"fixed twin: {m} virtual, delta={fixed[1]:g} (measured)": [],
                        "G's choice (surrogate)": [], "oracle grid search (surrogate)": []}
        picks = []
        for f in factors:
            w = replace(ref, **{field: getattr(ref, field) * f})
            xs.append(getattr(w, field))
            k, d, _ = g.choose(w)
            best = grid_best(sur, w, mc)
            vals = [np.mean(u_runs(allp, w)), np.mean(u_runs(fixed, w)),
                    float(planned_utility(w.array(), sur.predict(k, d), k, d, mc, m)), best["utility"]]
            for key, v in zip(rows, vals):
                rows[key].append(float(v))
            picks.append({field: xs[-1], "g_k": k, "g_delta": d, "oracle_k": best["k"], "oracle_delta": best["delta"]})
        files += figures.sweep(out, name, f"{'Fig 5' if field == 'alpha' else 'Fig 6'}: utility vs {field}", field, xs, rows)
        sweeps[field] = {"x": xs, "series": rows, "picks": picks}
    default = {"g": g.choose(ref), "oracle": grid_best(sur, ref, mc)}
    (out / "figures.json").write_text(json.dumps({"sweeps": sweeps, "default_choice": default}) + "\n")
    seconds = time.perf_counter() - t0
    summary = write_summary(out, sc, plan, mc, runs, by, points, sur, util, sweeps, default, refs, seconds, ray_address)
    log(f"reproduce: {len(files)} figure files and {summary.name} in {out} ({seconds:.0f} s)")
    return summary
