"""The ``mavtwin`` subcommands, one function each; ``HANDLERS`` maps a subcommand's name to
its function. User errors are raised as ``UserError`` and caught once, in ``main``."""

from __future__ import annotations

import sys
from pathlib import Path

from mavtwin.errors import ConfigError, UserError
from mavtwin.flags import given

ALL_WORLDS = "all"
MAIN_DEFAULTS = {"physical": 2}
"""The main job's K: 2 physical and 2 virtual UAVs (the rest are DQNConfig's defaults)."""


def _demo(args) -> int:
    from mavtwin.demo import fly, summary_table
    from mavtwin.twin.launch import FleetProcess

    with FleetProcess(args.count, "--speedup", str(args.speedup), "--seed", str(args.seed), base_port=args.base_port) as fleet:
        print(fleet.banner, flush=True)
        tracks = fly(fleet.urls, speed=args.speed_mps, leg_s=args.leg_s)
        counters = fleet.stop()
    print(summary_table(tracks))
    sent = sum(v["bytes_out"] for v in counters.get("vehicles", []))
    got = sum(v["bytes_in"] for v in counters.get("vehicles", []))
    print(f"fleet traffic: {sent} bytes vehicle->GCS, {got} bytes GCS->vehicle")
    return 0


def _scenario(args) -> int:
    import json
    from dataclasses import asdict

    from mavtwin.evaluation.reference import reference_figures
    from mavtwin.model.scenario import SECTIONS, load

    sc = load(args.scenario)
    figures = reference_figures(sc, args.horizon, args.beam)
    placement_sum, baselines, ceiling = figures["static_bound_per_slot"], figures["baselines"], figures["episode_upper_bound"]
    bound = placement_sum * sc.episode.slots
    world = figures.get("true_world")
    if args.json:
        print(json.dumps({"scenario": sc.name, **{k: asdict(getattr(sc, k)) for k in SECTIONS}, **figures}))
        return 0
    print(f"scenario {sc.name}: N={sc.users.count} users, M={sc.uavs.count} UAVs, {sc.area.width_m:g} x {sc.area.height_m:g} m, "
          f"h={sc.uavs.height_m:g} m, v={sc.uavs.speed_mps:g} m/s, {sc.episode.slots} slots of {sc.episode.tau_s:g} s")
    print(f"twin: noise model {sc.twin.noise_model}, delta={sc.twin.delta:g};  costs: {asdict(sc.costs)}")
    print(f"start sum rate (all at the hangar):   {figures['start_sum_rate']:9.1f} bit/s/Hz per slot")
    label = "static-placement upper bound:" if not sc.moving else "static placement (users at start):"
    print(f"{label:38}{placement_sum:9.1f} per slot ({figures['static_bound_per_user']:.2f} per user)")
    if sc.moving:
        m = sc.mobility
        print(f"users move ({m.model}, {m.speed_mps:g} m/s, pause {m.pause_s:g} s; the twin knows them {m.known}): every return "
              "below is flown through the judged episode's paths; the static placement is a reference, not a bound")
    labels = {"heuristic": "fly-to-placement heuristic", "greedy": "one-step greedy planner"}
    for name, b in baselines.items():
        print(f"{labels.get(name, name + ' planner') + ':':38}{b['return']:9.0f} per episode = {100 * b['share_of_bound']:.2f} % of "
              f"{sc.episode.slots} x {'that placement' if sc.moving else 'bound'}")
    if ceiling is not None:
        print(f"{'episode upper bound (any policy):':38}{ceiling:9.0f} per episode = {100 * ceiling / bound:.2f} % "
              f"(every UAV starts at the hangar, one step a slot)")
    else:
        print(f"{'episode upper bound (any policy):':38}  not computed: it takes the users to stand still")
    if world is not None:
        wb = world["bound_return"]
        print(f"in the true world (the physical UAVs report it; the figures above are the twin's model's): static bound "
              f"{wb / sc.episode.slots:.1f} per slot")
        for name, v in world["measured"].items():
            label = labels.get(name, name + " planner") + ", planned on the model:"
            print(f"  {label:58}{v:9.0f} = {100 * v / wb:.2f} % of the world's bound")
        print(f"  {'trajectory planner on the true world (an oracle):':58}{world['trajectory_on_truth']:9.0f} = "
              f"{100 * world['trajectory_on_truth'] / wb:.2f} %")
        print(f"  {'episode upper bound in the world (any policy):':58}{world['episode_upper_bound']:9.0f} = "
              f"{100 * world['episode_upper_bound'] / wb:.2f} %")
        print(f"  value of knowing the truth (that planner, truth over model): {100 * world['value_of_truth']:+.2f} %")
    return 0


def train_configs(args, defaults: dict | None = None):
    """(DQNConfig, RunConfig) from the flags: the preset, then every flag given."""
    from mavtwin.agent.config import DQNConfig, RunConfig

    over = {**(defaults or {}), **given(args, DQNConfig)}
    if isinstance(over.get("physical"), str):  # a K schedule: K at its start is the most it flies at once
        from mavtwin.agent.k_schedule import KSchedule

        if "physical_schedule" in over:
            raise ConfigError("--physical SCHEDULE and --physical-schedule say the same thing: give the schedule once")
        over["physical_schedule"], over["physical"] = over["physical"], KSchedule.parse(over["physical"]).first
    elif "physical_schedule" in over and "physical" not in over:
        from mavtwin.agent.k_schedule import KSchedule

        over["physical"] = KSchedule.parse(over["physical_schedule"]).first
    run = RunConfig(**given(args, RunConfig))
    if over.get("mavlink_worlds") == ALL_WORLDS:  # every world's physical UAVs: as many fleets as they need
        over["mavlink_worlds"] = over.get("n_envs", DQNConfig.n_envs)
    if run.vehicles and "physical" not in over and "mavlink_worlds" not in over:  # K from the URLs: one MAVLink world
        over["physical"] = len(run.vehicles)
        print(f"mavtwin: --physical not given: K = {len(run.vehicles)}, one physical UAV per vehicle URL", file=sys.stderr)
    if run.vehicles and "mavlink_worlds" not in over:  # as many worlds as the vehicles fill
        k = over.get("physical", 0)
        if k == 0 or len(run.vehicles) % k:
            raise ConfigError(f"--vehicles names {len(run.vehicles)} URL(s): not a multiple of --physical {k} "
                              "(K URLs per MAVLink world, world-major)")
        over["mavlink_worlds"] = len(run.vehicles) // k
    cfg = DQNConfig.preset(getattr(args, "preset", None) or "tuned", **over)
    if run.vehicles and cfg.mavlink_worlds == 0:
        raise ConfigError("--vehicles needs physical UAVs flown over MAVLink: set --physical K and leave --mavlink-worlds above 0")
    return cfg, run


def _run_train(cfg, run, out: Path, resume: bool):
    from mavtwin.agent.dqn import train

    res = train(cfg, run, run_dir=out, resume=resume, progress=True)
    print(f"run: {out}")
    import json

    result = json.loads((out / "result.json").read_text())
    if res.share_of_bound is not None:
        print(f"physical-space return (greedy, noiseless): {res.physical_return:.0f} = {100 * res.share_of_bound:.2f} % of "
              f"the static bound x {res.slots} slots ({res.bound_return:.0f}); {res.seconds:.1f} s")
    else:  # a fair or weighted objective: that placement bounds only the unweighted sum rate
        print(f"physical-space return (greedy, noiseless) of the {result['objective']} objective: {res.physical_return:.1f}; the sum "
              f"rate's static placement held {res.slots} slots gives {result['placement_return']:.1f} (a reference, not a bound); "
              f"{res.seconds:.1f} s")
    if result.get("priced_traffic_bytes") is not None:
        print(f"training cost: {result['training_traffic_bytes'] / 1000:.1f} kB and {result['training_energy_j'] / 1000:.1f} kJ "
              f"measured over {result['training_measured_uav_slots']} UAV-slots on MAVLink; priced over all "
              f"{result['training_physical_uav_slots']} physical UAV-slots: {result['priced_traffic_bytes'] / 1000:.1f} kB "
              f"and {result['priced_energy_j'] / 1000:.1f} kJ")
    from mavtwin.twin.cost_phases import energy_gaps

    for line in energy_gaps(result.get("training_energy_unreported"), result.get("training_energy_estimated")):
        print(line)
    return res


def _train(args) -> int:
    import time

    cfg, run = train_configs(args)
    out = Path(args.out or f"runs/{time.strftime('%Y%m%d-%H%M%S')}-K{cfg.physical}-d{cfg.delta:g}-s{cfg.seed}")
    _run_train(cfg, run, out, args.resume)
    return 0


def _run_evaluate(run: str, vehicles, clock, signing_key, as_json: bool) -> dict:
    import json

    from mavtwin.evaluation.evaluate import evaluate_run

    res = evaluate_run(run, list(vehicles) if vehicles else None, clock, signing_key)
    if as_json:
        print(json.dumps({k: v for k, v in res.items() if k != "report"}))
        return res
    print(f"physical-space evaluation of {res['run']}: {res['slots']} slots, return {res['return']:.0f}, "
          f"average sum rate R = {res['sum_rate']:.1f} bit/s/Hz per slot; its logs: {res['tlog_dir']}")
    print(res["report"])
    from mavtwin.twin.cost_phases import energy_gaps, split_table

    print("\n".join(split_table({"training (measured)": res.get("training_cost_phases"),
                                  "this flight (not priced)": res.get("evaluation_cost_phases")})))
    st = res["staleness"]
    print(f"mirror staleness: {sum(st['stale_slots'])} of {st['slots'] * len(st['stale_slots'])} vehicle-slots without their sample "
          f"(max {max(st['max_stale_ms'], default=0)} ms behind); frames lost on the link: {sum(st['lost_frames'])}")
    for line in energy_gaps(res.get("evaluation_energy_unreported"), res.get("evaluation_energy_estimated")):
        print(line)
    return res


def _evaluate(args) -> int:
    _run_evaluate(args.run, args.vehicles, args.clock, args.signing_key, args.json)
    return 0


def _replay(args) -> int:
    import json

    from mavtwin.model.scenario import load
    from mavtwin.tlog.replay import format_summary, load_logs, run_pricing, summarise, write_outputs

    paths = []
    for p in map(Path, args.logs):
        paths += sorted(p.glob("*.tlog")) if p.is_dir() else [p]
    if not paths:
        raise UserError(f"no .tlog files in {', '.join(args.logs)}")
    sc = load(args.scenario)
    log = load_logs(paths)
    summary, fl, g = summarise(log, sc, run_pricing(paths))
    if args.out:
        summary["files"] = [str(f) for f in write_outputs(summary, fl, g, sc, Path(args.out))]
    if args.to_transitions:
        from mavtwin.tlog.slots import save_transitions, transitions

        if g is None:
            raise UserError("the log has no position samples: no transitions to make")
        tr = transitions(g, sc)
        summary["transitions"] = {"file": str(save_transitions(tr, args.to_transitions, sc)), "count": len(tr["obs"])}
    print(json.dumps({k: v for k, v in summary.items() if k != "report"}) if args.json else format_summary(summary))
    if not summary["slots"]:  # nothing was flown on the slot grid: no cost report means anything
        raise UserError(f"{', '.join(map(str, paths))}: no whole slot of {sc.episode.tau_s:g} s from the first velocity "
                        "set-point (a truncated log, or one with no guided flight): nothing to price")
    if "transitions" in summary and not args.json:
        print(f"transitions: {summary['transitions']['count']} written to {summary['transitions']['file']}")
    if args.serve:
        from mavtwin.tlog.serve import serve

        print(f"serving {args.serve} at {args.speedup:g}x ...", file=sys.stderr, flush=True)
        sent = serve(log, fl, args.serve, args.speedup)
        print(f"served {sent} vehicle frames", file=sys.stderr)
    return 0


def _keygen(args) -> int:
    from sim_vehicles.wire.signing import write_key

    try:
        print(f"signing key written to {write_key(args.file)} (mode 0600): give it to sim-vehicles and mavtwin with --signing-key")
    except FileExistsError:
        raise UserError(f"{args.file} exists: keys are never overwritten") from None
    except OSError as exc:
        raise UserError(f"cannot write {args.file}: {exc.strerror}") from None
    return 0


def _preflight(args) -> int:
    from mavtwin.model.scenario import load
    from mavtwin.twin.preflight import preflight, table

    urls = [u for u in args.vehicles.split(",") if u]
    results = preflight(urls, load(args.scenario), args.signing_key, args.timeout_s)
    print(table(results))
    nogo = [(url, c.name) for url, checks in results for c in checks if not c.go]
    print(f"{'NO-GO' if nogo else 'GO'}: {len(urls)} vehicle(s), {len(nogo)} no-go row(s)")
    return 1 if nogo else 0


def _hand_back(args) -> int:
    from mavtwin.run.dir import RunDir

    RunDir(args.run_dir).hand_back()
    print(f"{args.run_dir}: the taken vehicles are handed back; the run brings them up at its next check")
    return 0


def _reproduce(args) -> int:
    from mavtwin.experiments.design import QUICK, full_plan
    from mavtwin.experiments.reproduce import Overrides, reproduce

    if args.seeds == 1:
        raise ConfigError("--seeds: at least 2 seeds are needed for an interval")
    plan = Overrides(args.seeds, args.steps, args.preset, args.sparse_deltas, args.precision).apply(QUICK if args.quick else full_plan(args.scenario))
    log = lambda s: print(s, file=sys.stderr, flush=True)  # noqa: E731
    if args.only == "schedules":
        from mavtwin.experiments.reproduce import calibrate
        from mavtwin.experiments.schedules import schedule_experiment

        mc, _ = calibrate(args.scenario, plan, Path(args.out))  # the price of a UAV-slot, measured on MAVLink (kept)
        path = schedule_experiment(args.out, args.scenario, plan, mc, workers=args.workers, ray_address=args.ray, log=log)
    elif args.only in ("world", "world-main"):
        from mavtwin.experiments.world_value import world_experiment

        path = world_experiment(args.out, args.scenario, plan, workers=args.workers, ray_address=args.ray, log=log,
                                main_only=args.only == "world-main")
    else:
        path = reproduce(args.out, workers=args.workers, ray_address=args.ray, scenario=args.scenario, plan=plan, log=log)
    print(f"summary: {path}")
    return 0


def _plan(args) -> int:
    import json
    from dataclasses import replace

    from mavtwin.model.costs import Weights, planned_utility
    from mavtwin.model.scenario import load
    from mavtwin.planner.load import load_planner
    from mavtwin.planner.oracle import grid_best, indistinct

    sc = load(args.scenario)
    sur, g, mc = load_planner(Path(args.fit))
    w = replace(Weights.of(sc.costs), **given(args, Weights))
    k, d, k_relaxed = g.choose(w)
    u_g = float(planned_utility(w.array(), sur.predict(k, d), k, d, mc, sur.m))
    lo, hi = (float(x) for x in sur.interval(k, d))
    best = grid_best(sur, w, mc)
    tie = indistinct(sur, w, mc)
    out = {"weights": vars(w), "g": {"k": k, "k_relaxed": k_relaxed, "delta": d, "utility": u_g, "performance": float(sur.predict(k, d)),
                                     "performance_interval": [lo, hi]},
           "oracle": best, "cannot_be_told_apart": tie, "fit": str(args.fit)}
    if args.json:
        print(json.dumps(out))
        return 0
    print("weights: " + ", ".join(f"{n}={v:g}" for n, v in vars(w).items()))
    print(f"G's choice:     K = {k} (relaxed {k_relaxed:.2f}), delta = {d:.3f};  predicted R {out['g']['performance']:.1f} "
          f"(95 % band {lo:.1f}-{hi:.1f}), U = {u_g:.2f}")
    print(f"oracle (grid):  K = {best['k']}, delta = {best['delta']:.3f};  predicted R {best['performance']:.1f}, U = {best['utility']:.2f}")
    print(f"G's shortfall from the oracle: {best['utility'] - u_g:.2f}")
    print("cannot be told apart from the oracle's best (predicted U within the surrogate's 95 % interval of the best's):")
    for t in tie:
        print(f"  K = {t['k']}: delta {t['delta_min']:.3g} to {t['delta_max']:.3g} ({100 * t['share_of_delta_grid']:.0f} % of the fitted span's grid)")
    return 0


def _report(args) -> int:
    from mavtwin.evaluation.report import write_report

    print(f"report: {write_report(args.run)}")
    return 0


def _main_job(args) -> int:
    """Train K physical + (M-K) virtual at delta, fly the policy over MAVLink, write the report."""
    import shutil

    from mavtwin.evaluation.report import write_report

    cfg, run = train_configs(args, MAIN_DEFAULTS)
    out = Path(args.out)
    if out.exists() and not args.resume:
        shutil.rmtree(out)
    _run_train(cfg, run, out, args.resume)
    _run_evaluate(str(out), None, None, None, as_json=False)
    print(f"report: {write_report(out)}")
    return 0


HANDLERS = {"demo": _demo, "scenario": _scenario, "train": _train, "evaluate": _evaluate, "report": _report,
            "replay": _replay, "keygen": _keygen, "hand-back": _hand_back, "preflight": _preflight, "reproduce": _reproduce, "plan": _plan, "main": _main_job}
