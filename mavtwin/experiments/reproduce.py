"""``mavtwin reproduce``: the paper's five experiments, made to decide its claims.

One sweep of training runs over a staged design of (K, δ, noise model) points, every point
under every seed (``design.py``), feeds everything: figures 2-4 plot the runs; the twin's
tolerance comes from fig 3's sweep; the surrogate is fitted to the per-pair runs with a
bootstrap band; G chooses from it, and figs 5-6 are then *measured* at G's choices. Every
claim is one paired difference over the seeds, judged by one rule (``stats.paired``). The
training cost is measured per physical UAV-slot on a MAVLink run made first, and priced
over all the training data's physical UAV-slots.
"""

from __future__ import annotations

import json
import tempfile
import time
from dataclasses import asdict, dataclass, replace
from pathlib import Path

import numpy as np
import torch

from mavtwin.envs.truth import bound_return, world_baselines
from mavtwin.experiments import design, figures
from mavtwin.experiments.claims import Results
from mavtwin.experiments.design import FULL, PER_PAIR, QUICK, REWARD, Plan
from mavtwin.experiments.measurements import Measurements
from mavtwin.experiments.summary import write_summary
from mavtwin.experiments.tolerance import tolerance
from mavtwin.model.baselines import heuristic_return
from mavtwin.model.costs import MeasuredCosts, Weights
from mavtwin.model.scenario import load
from mavtwin.planner.g_net import train_g
from mavtwin.planner.oracle import grid_best
from mavtwin.planner.surrogate import fit

LEVELS = (0.01, 0.05)


def calibrate(scenario: str, plan: Plan) -> tuple[MeasuredCosts, dict]:
    """Train K = 1 with its physical UAV on MAVLink (W = 1) at the sweep's budget; what one
    physical UAV-slot cost there."""
    from mavtwin.agent.dqn import DQNConfig, train

    with tempfile.TemporaryDirectory() as d:
        cfg = DQNConfig(scenario=scenario, physical=1, delta=plan.paper_delta, seed=0, steps=plan.steps, n_envs=plan.n_envs,
                        mavlink_worlds=1, select_every=0)
        train(cfg, run_dir=d)
        res = json.loads((Path(d) / "result.json").read_text())
    slots = res["training_measured_uav_slots"]
    mc = MeasuredCosts(res["training_traffic_bytes"] / 1000.0 / slots, res["training_energy_j"] / 1000.0 / slots, plan.steps, slots)
    return mc, {k: res[k] for k in ("training_traffic_bytes", "training_energy_j", "training_measured_uav_slots",
                                    "training_physical_uav_slots", "priced_traffic_bytes", "priced_energy_j", "mavlink_worlds")}


@dataclass(frozen=True)
class Overrides:
    """Command-line changes to a plan: fewer or more seeds, another budget, a sparser δ grid."""

    seeds: int | None = None
    steps: int | None = None
    preset: str | None = None
    sparse: bool = False
    """Every other δ of fig 3's grids (the exact twin's 0.1 and the paper's δ kept): fewer
    points rather than fewer seeds, where a budget would not fit otherwise."""

    def apply(self, plan: Plan) -> Plan:
        if self.preset is not None:
            from mavtwin.agent.config import DQNConfig

            DQNConfig.preset(self.preset)  # an unknown name fails here, before any run
            plan = replace(plan, preset=self.preset)
        if self.seeds is not None:
            plan = replace(plan, seeds=tuple(range(self.seeds)))
        if self.steps is not None:
            plan = replace(plan, steps=self.steps)
        if self.sparse:
            pp = plan.per_pair_deltas
            keep = set(pp[pp.index(plan.paper_delta)::2]) | {pp[0]}
            plan = replace(plan, per_pair_deltas=tuple(d for d in pp if d in keep), reward_deltas=plan.reward_deltas[::2])
        return plan


def reproduce(out: str | Path, quick: bool = False, workers: int | None = None, ray_address: str | None = None,
              scenario: str = "paper", plan: Plan | None = None, log=print) -> Path:
    t0 = time.perf_counter()
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    sc = load(scenario)
    m = sc.uavs.count
    plan = plan or (QUICK if quick else FULL)
    log(f"reproduce: {plan.steps} transitions a run, seeds {list(plan.seeds)}{' (smoke test: no verdicts)' if not plan.resolve else ''}")
    mc, calib = calibrate(scenario, plan)
    log(f"measured per physical UAV-slot on MAVLink ({mc.measured_uav_slots} UAV-slots): {mc.kbyte_per_uav_slot:.4f} kB, "
        f"{mc.kjoule_per_uav_slot:.4f} kJ; priced per physical UAV over a run: {mc.kbyte_per_uav:.0f} kB, {mc.kjoule_per_uav:.0f} kJ")
    runs = Measurements(out, plan, scenario, workers, ray_address, log)
    by = runs.measure(design.first_stage(m, plan), "stage 1 (all-physical, the noise sweeps, fig 2 at the paper's delta)")
    R = {p: np.array([r["sum_rate"] for r in rs]) for p, rs in by.items()}
    allp = (m, 0.0, PER_PAIR)
    grids = {PER_PAIR: plan.per_pair_deltas, REWARD: plan.reward_deltas}
    tol = {model: {lvl: tolerance(g, R[allp], [R[(0, d, model)] for d in g], lvl) for lvl in LEVELS} for model, g in grids.items()}
    d2, pts2 = design.second_stage(m, plan, tol[PER_PAIR][0.01]["delta"])
    by.update(runs.measure(pts2, f"stage 2 (fig 2 at delta = {d2:g}, past the 1 % tolerance)"))

    pp = [r for p, rs in by.items() if p[2] == PER_PAIR for r in rs]
    sur = fit(m, [r["physical"] for r in pp], [r["delta"] for r in pp], [r["sum_rate"] for r in pp], seeds=[r["seed"] for r in pp])
    sur.save(out / "surrogate.json")
    ref = Weights.of(sc.costs)
    g = train_g(sur, ref, mc)
    torch.save({"state": g.state_dict(), "ref": asdict(ref), "measured_costs": asdict(mc)}, out / "g.pt")

    choices = {}
    for field in ("alpha", "beta"):
        for f in plan.factors:
            w = replace(ref, **{field: getattr(ref, field) * f})
            k, d, _ = g.choose(w)
            choices[(field, f)] = {"weights": w, "g": (k, d), "point": design.snap(k, d, m, plan.snap_per_decade),
                                   "oracle": grid_best(sur, w, mc)}
    pts3 = list(dict.fromkeys(c["point"] for c in choices.values()))
    by.update(runs.measure(pts3, "stage 3 (figs 5-6 measured at G's choices)"))

    # in a true world the bound and the heuristic are the world's (the heuristic plans on the model, flies in the world)
    world = world_baselines(sc) if sc.twin.physical_rates == "reported" else None
    res = Results(sc=sc, plan=plan, mc=mc, calibration=calib, by=by, sur=sur, ref=ref, tol=tol, d2=d2, choices=choices,
                  fixed=(0, plan.paper_delta, PER_PAIR), bound=bound_return(sc) / sc.episode.slots,
                  heuristic=(world["measured"]["heuristic"] if world else heuristic_return(sc)) / sc.episode.slots)
    files = figures.draw_all(out, res)
    (out / "measurements.json").write_text(json.dumps({
        "scenario": scenario, "plan": asdict(plan), "measured_costs": asdict(mc), "calibration": calib,
        "tolerance": {m_: {str(k): v for k, v in t.items()} for m_, t in tol.items()}, "fig2_past_tolerance_delta": d2,
        "runs": [r for rs in by.values() for r in rs]}) + "\n")
    (out / "figures.json").write_text(json.dumps(res.choices_json()) + "\n")
    seconds = time.perf_counter() - t0
    summary = write_summary(out, res, seconds, ray_address, kept=runs.kept)
    log(f"reproduce: {len(files)} figure files and {summary.name} in {out} ({seconds:.0f} s)")
    if world:
        from mavtwin.experiments.world_value import world_experiment

        w = world_experiment(out, scenario, plan, workers, ray_address, log)
        with summary.open("a") as f:
            f.write(f"\n## In the true world\n\nThis scenario's physical UAVs measure a world the twin's model gets wrong: "
                    f"[{w.name}]({w.name}) asks whether they are worth flying, K = 0..M with calibration on and off.\n")
    return summary
