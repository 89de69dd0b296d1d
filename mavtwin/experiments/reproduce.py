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
import os
import tempfile
import time
from dataclasses import asdict, dataclass, replace
from pathlib import Path

import numpy as np
import torch

from mavtwin.experiments import design, figures, g_check
from mavtwin.experiments.claims import Results
from mavtwin.experiments.design import PER_PAIR, QUICK, REWARD, Plan, full_plan
from mavtwin.experiments.measurements import Measurements
from mavtwin.experiments.summary import write_summary
from mavtwin.experiments.summary_facts import write_facts
from mavtwin.experiments.tolerance import tolerance
from mavtwin.model.baselines import heuristic_return
from mavtwin.model.costs import MeasuredCosts, Weights, planned_utility
from mavtwin.model.scenario import load
from mavtwin.oracle.truth import bound_return, random_headings, world_baselines
from mavtwin.planner.g_net import train_g
from mavtwin.planner.oracle import grid_best
from mavtwin.planner.surrogate import fit
from mavtwin.run.provenance import stamp

LEVELS = (0.01, 0.05)


def calibrate(scenario: str, plan: Plan, out: Path | None = None) -> tuple[MeasuredCosts, dict]:
    """Train K = 1 with its physical UAV on MAVLink (W = 1) at the sweep's budget; what one
    physical UAV-slot cost there. Kept in ``out/calibration.json``, so that a reproduce started
    again flies it only once."""
    from mavtwin.agent.dqn import DQNConfig, train

    kept = out / "calibration.json" if out is not None else None
    key = {"scenario": scenario, "steps": plan.steps, "n_envs": plan.n_envs, "delta": plan.paper_delta}
    if kept is not None and kept.exists():
        saved = json.loads(kept.read_text())
        if saved.get("key") == key:
            return MeasuredCosts(**saved["measured_costs"]), saved["calibration"]
    with tempfile.TemporaryDirectory() as d:
        cfg = DQNConfig(scenario=scenario, physical=1, delta=plan.paper_delta, seed=0, steps=plan.steps, n_envs=plan.n_envs,
                        mavlink_worlds=1, select_every=0)
        train(cfg, run_dir=d)
        res = json.loads((Path(d) / "result.json").read_text())
    slots = res["training_measured_uav_slots"]
    mc = MeasuredCosts(res["training_traffic_bytes"] / 1000.0 / slots, res["training_energy_j"] / 1000.0 / slots, plan.steps, slots)
    calib = {k: res[k] for k in ("training_traffic_bytes", "training_energy_j", "training_measured_uav_slots",
                                 "training_physical_uav_slots", "priced_traffic_bytes", "priced_energy_j", "mavlink_worlds")}
    if kept is not None:
        tmp = kept.with_suffix(".tmp")
        tmp.write_text(json.dumps({"key": key, "measured_costs": asdict(mc), "calibration": calib}) + "\n")
        os.replace(tmp, kept)
    return mc, calib


@dataclass(frozen=True)
class Overrides:
    """Command-line changes to a plan: fewer or more seeds, another budget, a sparser δ grid."""

    seeds: int | None = None
    steps: int | None = None
    preset: str | None = None
    sparse: bool = False
    """Every other δ of fig 3's grids (the exact twin's 0.1 and the paper's δ kept): fewer
    points rather than fewer seeds, where a budget would not fit otherwise."""
    precision: str | None = None

    def apply(self, plan: Plan) -> Plan:
        if self.preset is not None:
            from mavtwin.agent.config import DQNConfig

            DQNConfig.preset(self.preset)  # an unknown name fails here, before any run
            plan = replace(plan, preset=self.preset)
        if self.precision is not None:
            plan = replace(plan, precision=self.precision)
        if self.seeds is not None:
            plan = replace(plan, seeds=tuple(range(self.seeds)))
        if self.steps is not None:
            plan = replace(plan, steps=self.steps)
        if self.sparse:
            pp = plan.per_pair_deltas
            keep = set(pp[pp.index(plan.paper_delta)::2]) | {pp[0]}
            plan = replace(plan, per_pair_deltas=tuple(d for d in pp if d in keep), reward_deltas=plan.reward_deltas[::2])
        return plan


def g_choices(sur, g, ref: Weights, mc: MeasuredCosts, plan: Plan, m: int) -> dict:
    """(weight, factor) -> the weights, G's raw (K, δ), its snapped proposal, the oracle's pick
    and the candidates the surrogate cannot tell apart from its best."""
    choices = {}
    for field in ("alpha", "beta"):
        for f in plan.factors:
            w = replace(ref, **{field: getattr(ref, field) * f})
            k, d, _ = g.choose(w)
            proposal = design.snap(k, d, m, plan.snap_per_decade)
            choices[(field, f)] = {"weights": w, "g": (k, d), "proposal": proposal, "oracle": grid_best(sur, w, mc),
                                   "candidates": g_check.candidates(sur, w, mc, plan.snap_per_decade, proposal, plan.g_candidates)}
    return choices


def decide(sc, plan: Plan, mc: MeasuredCosts, calib: dict, runs) -> tuple[Results, object]:
    """Stages 1-4, each trained through ``runs.measure(points, stage)``, and the results they
    make; G is returned beside them."""
    m = sc.uavs.count
    by = runs.measure(design.first_stage(m, plan), "stage 1 (all-physical, the noise sweeps, fig 2 at the paper's delta)")
    R = {p: np.array([r["sum_rate"] for r in rs]) for p, rs in by.items()}
    allp = (m, 0.0, PER_PAIR)
    grids = {PER_PAIR: plan.per_pair_deltas, REWARD: plan.reward_deltas}
    tol = {model: {lvl: tolerance(g, R[allp], [R[(0, d, model)] for d in g], lvl) for lvl in LEVELS} for model, g in grids.items()}
    d2, pts2 = design.second_stage(m, plan, tol[PER_PAIR][0.01]["delta"])
    by.update(runs.measure(pts2, f"stage 2 (fig 2 at delta = {d2:g}, past the 1 % tolerance)"))
    pp = [r for p, rs in by.items() if p[2] == PER_PAIR for r in rs]
    sur = fit(m, [r["physical"] for r in pp], [r["delta"] for r in pp], [r["sum_rate"] for r in pp], seeds=[r["seed"] for r in pp])
    ref = Weights.of(sc.costs)
    g = train_g(sur, ref, mc)
    choices = g_choices(sur, g, ref, mc, plan, m)
    by.update(runs.measure(list(dict.fromkeys(c["proposal"] for c in choices.values())), "stage 3 (figs 5-6 at G's proposals)"))
    first = sorted(choices, key=lambda key: key[1] != 1.0)  # the scenario's own weights first
    extra = list(dict.fromkeys(p for key in first for p in choices[key]["candidates"] if p not in by))[:plan.g_extra]
    by.update(runs.measure(extra, f"stage 4 (G's candidates that the surrogate cannot tell apart, at most {plan.g_extra})"))
    for c in choices.values():  # G's choice: its best measured candidate
        c["candidates"] = [p for p in c["candidates"] if p in by]
        U = {p: planned_utility(c["weights"].array(), np.array([r["sum_rate"] for r in by[p]]), p[0], p[1], mc, m)
             for p in c["candidates"]}
        c["point"] = g_check.best_measured(U, c["candidates"])
    # in a true world the bound and the heuristic are the world's (the heuristic plans on the model, flies in the world)
    world = world_baselines(sc) if sc.twin.physical_rates == "reported" else None
    res = Results(sc=sc, plan=plan, mc=mc, calibration=calib, by=by, sur=sur, ref=ref, tol=tol, d2=d2, choices=choices,
                  fixed=(0, plan.paper_delta, PER_PAIR), bound=bound_return(sc) / sc.episode.slots,
                  heuristic=(world["measured"]["heuristic"] if world else heuristic_return(sc)) / sc.episode.slots,
                  floor=float(random_headings(sc).mean()))
    return res, g


def reproduce(out: str | Path, quick: bool = False, workers: int | None = None, ray_address: str | None = None,
              scenario: str = "paper", plan: Plan | None = None, log=print) -> Path:
    t0 = time.perf_counter()
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    sc = load(scenario)
    plan = plan or (QUICK if quick else full_plan(scenario))
    log(f"reproduce: {plan.steps} transitions a run, seeds {list(plan.seeds)}{' (smoke test: no verdicts)' if not plan.resolve else ''}")
    mc, calib = calibrate(scenario, plan, out)
    log(f"measured per physical UAV-slot on MAVLink ({mc.measured_uav_slots} UAV-slots): {mc.kbyte_per_uav_slot:.4f} kB, "
        f"{mc.kjoule_per_uav_slot:.4f} kJ; priced per physical UAV over a run: {mc.kbyte_per_uav:.0f} kB, {mc.kjoule_per_uav:.0f} kJ")
    runs = Measurements(out, plan, scenario, workers, ray_address, log)
    res, g = decide(sc, plan, mc, calib, runs)
    res.sur.save(out / "surrogate.json")
    torch.save({"state": g.state_dict(), "ref": asdict(res.ref), "measured_costs": asdict(mc)}, out / "g.pt")
    files = figures.draw_all(out, res)
    (out / "measurements.json").write_text(json.dumps({
        **stamp(), "scenario": scenario, "plan": asdict(plan), "measured_costs": asdict(mc), "calibration": calib,
        "tolerance": {m_: {str(k): v for k, v in t.items()} for m_, t in res.tol.items()}, "fig2_past_tolerance_delta": res.d2,
        "runs": [r for rs in res.by.values() for r in rs]}) + "\n")
    (out / "figures.json").write_text(json.dumps(res.choices_json()) + "\n")
    seconds = time.perf_counter() - t0
    summary = write_summary(out, res, seconds, ray_address, kept=runs.kept)
    write_facts(out, res, seconds)
    log(f"reproduce: {len(files)} figure files and {summary.name} in {out} ({seconds:.0f} s)")
    if res.world:
        from mavtwin.experiments.world_value import world_experiment

        w = world_experiment(out, scenario, plan, workers, ray_address, log)
        total = time.perf_counter() - t0
        with summary.open("a") as f:
            f.write(f"\n## In the true world\n\nThis scenario's physical UAVs measure a world the twin's model gets wrong: "
                    f"[{w.name}]({w.name}) asks whether they are worth flying, K = 0..M with calibration on and off. The whole "
                    f"reproduce, that experiment included, ran in {total:.0f} s ({total / 3600:.2f} h).\n")
        log(f"reproduce: done in {total:.0f} s, the world experiment included")
    return summary
