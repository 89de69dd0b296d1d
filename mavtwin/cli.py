"""``mavtwin``: the twin's command line.

Every flag of ``train`` (and ``main``, ``evaluate``, ``plan``) is made from a config
dataclass field (``flags.py``). User errors are one type (``UserError``), caught once here.
"""

from __future__ import annotations

import argparse
import sys
from importlib.metadata import version
from pathlib import Path

from mavtwin.errors import ConfigError, FieldError, UserError
from mavtwin.flags import add_fields, given
from sim_vehicles.wire.cli_args import OneLineParser, checked, list_of, positive
from sim_vehicles.wire.urls import parse as parse_url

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
    print(f"static-placement upper bound:         {placement_sum:9.1f} per slot ({figures['static_bound_per_user']:.2f} per user)")
    labels = {"heuristic": "fly-to-placement heuristic", "greedy": "one-step greedy planner"}
    for name, b in baselines.items():
        print(f"{labels.get(name, name + ' planner') + ':':38}{b['return']:9.0f} per episode = {100 * b['share_of_bound']:.2f} % of "
              f"{sc.episode.slots} x bound")
    print(f"{'episode upper bound (any policy):':38}{ceiling:9.0f} per episode = {100 * ceiling / bound:.2f} % "
          f"(every UAV starts at the hangar, one step a slot)")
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


def _train_configs(args, defaults: dict | None = None):
    """(DQNConfig, RunConfig) from the flags: the preset, then every flag given."""
    from mavtwin.agent.config import DQNConfig, RunConfig

    over = {**(defaults or {}), **given(args, DQNConfig)}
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
    print(f"physical-space return (greedy, noiseless): {res.physical_return:.0f} = {100 * res.share_of_bound:.2f} % of "
          f"the static bound x {res.slots} slots ({res.bound_return:.0f}); {res.seconds:.1f} s")
    import json

    result = json.loads((out / "result.json").read_text())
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

    cfg, run = _train_configs(args)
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


def _reproduce(args) -> int:
    from mavtwin.experiments.design import FULL, QUICK
    from mavtwin.experiments.reproduce import Overrides, reproduce

    if args.seeds == 1:
        raise ConfigError("--seeds: at least 2 seeds are needed for an interval")
    plan = Overrides(args.seeds, args.steps, args.preset, args.sparse_deltas).apply(QUICK if args.quick else FULL)
    log = lambda s: print(s, file=sys.stderr, flush=True)  # noqa: E731
    if args.only in ("world", "world-main"):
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

    cfg, run = _train_configs(args, MAIN_DEFAULTS)
    out = Path(args.out)
    if out.exists() and not args.resume:
        shutil.rmtree(out)
    _run_train(cfg, run, out, args.resume)
    _run_evaluate(str(out), None, None, None, as_json=False)
    print(f"report: {write_report(out)}")
    return 0


def _worlds_flag(parser) -> None:
    """--mavlink-worlds: a count, or 'all' (every batched world; past 250 vehicles the launched
    simulator hosts them as several fleets on one lockstep clock)."""
    from mavtwin.agent.config import DQNConfig
    from mavtwin.flags import field_docs

    def worlds(text: str):
        if text == ALL_WORLDS:
            return text
        try:
            n = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected a count of worlds or 'all', got {text!r}") from None
        if n < 0:
            raise argparse.ArgumentTypeError(f"must be >= 0 or 'all', got {n}")
        return n

    parser.add_argument("--mavlink-worlds", type=worlds, default=None, metavar="W|all",
                        help=f"{field_docs(DQNConfig)['mavlink_worlds']} 'all': every world (default: {DQNConfig.mavlink_worlds})")


def _about(text: str, example: str) -> str:
    """A subcommand's help: what it does, then an example to copy."""
    return f"{text}\n\nexample:\n  {example}"


def build_parser() -> argparse.ArgumentParser:
    from mavtwin.agent.config import PRESETS, DQNConfig, RunConfig
    from mavtwin.model.costs import Weights

    p = OneLineParser(prog="mavtwin", description="mavtwin: the digital twin and trainer of a MAVLink UAV fleet. "
                      "Each subcommand's --help has an example.")
    p.add_argument("--version", action="version", version=f"mavtwin {version('mavtwin')}")
    sub = p.add_subparsers(dest="command", required=True)
    d = sub.add_parser("demo", help="launch a simulated fleet, fly a square per vehicle, print telemetry",
                       description=_about('Launches a simulated fleet, flies a square per vehicle with pymavlink as the ground station, and prints a telemetry summary per vehicle.', 'mavtwin demo --count 4 --speedup 5'))
    d.add_argument("--count", type=int, default=4, choices=range(1, 65), metavar="N", help="vehicles (1-64)")
    d.add_argument("--base-port", type=positive(int), default=None, help="first vehicle port (default: a free range)")
    d.add_argument("--speedup", type=positive(float), default=5.0, help="simulated seconds per wall second (default: 5)")
    d.add_argument("--speed-mps", type=positive(float), default=8.0, help="leg speed, m/s (default: 8)")
    d.add_argument("--leg-s", type=positive(float), default=5.0, help="leg duration in vehicle time, s (default: 5)")
    d.add_argument("--seed", type=int, default=0, help="the fleet's sensor-noise seed (default: 0)")
    d.set_defaults(func=_demo)
    sc = sub.add_parser("scenario", help="print a scenario's constants, its static bound and the heuristic's score",
                       description=_about("Prints a scenario's constants, the start sum rate, the static-placement bound, every model-based baseline and the episode upper bound (cached on disk: a second call is quick).", 'mavtwin scenario --scenario paper-shadowed --json'))
    sc.add_argument("--scenario", default="paper", help="packaged name or path to a .toml file (default: paper)")
    sc.add_argument("--json", action="store_true", help="machine-readable output")
    sc.add_argument("--horizon", type=positive(int), default=3, help="the beam planner's horizon, slots (default: 3)")
    sc.add_argument("--beam", type=positive(int), default=16, help="the beam planner's width (default: 16)")
    sc.set_defaults(func=_scenario)
    t = sub.add_parser("train", help="train the DQN over the mixed fleet (physical UAVs over MAVLink)",
                       description=_about("Trains the DQN over the mixed fleet: K physical UAVs (MAVLink vehicles in the first worlds; a lockstep fleet is launched when --vehicles is left out) and M-K virtual ones with the twin's noise. Without --physical, K is the number of --vehicles URLs.", 'mavtwin train --physical 2 --vehicles udpout:127.0.0.1:14560,udpout:127.0.0.1:14561 --clock udpout:127.0.0.1:14559 --out runs/try'))
    t.add_argument("--preset", choices=sorted(PRESETS), default=None, help="'quality': more gradient steps per transition; 'fleet': quality with per-UAV credit and guided exploration (M >= 8); 'best-m4': fleet with shorter exploration and 6 gradient steps (M <= 4); 'fleet-imitate': fleet with a weak pull toward the heuristic's headings (M = 16); 'paper': the paper's plain DQN; flags given override it (default: tuned)")
    add_fields(t, DQNConfig, skip=("mavlink_worlds",))
    _worlds_flag(t)
    add_fields(t, RunConfig)
    t.add_argument("--out", default=None, help="run directory (default: runs/<time>-K<k>-d<delta>-s<seed>)")
    t.add_argument("--resume", action="store_true", help="continue from the run directory's checkpoint")
    t.set_defaults(func=_train)
    e = sub.add_parser("evaluate", help="fly a trained run in the physical space over MAVLink and price it",
                       description=_about("Flies a trained run's policy in the physical space: all M UAVs are MAVLink vehicles, with no noise. It needs M vehicle URLs, or launches M simulated vehicles when --vehicles is left out. Prints R, each cost term and the utility U.", 'mavtwin evaluate runs/try'))
    e.add_argument("run", help="run directory")
    add_fields(e, RunConfig, only=("vehicles", "clock", "signing_key"))
    e.add_argument("--json", action="store_true", help="every figure as one JSON line")
    e.set_defaults(func=_evaluate)
    r = sub.add_parser("report", help="write report.md, convergence.png and trajectory.png for a run",
                       description=_about('Writes RUN/report.md, convergence.png and trajectory.png for a trained (and evaluated) run.', 'mavtwin report runs/try'))
    r.add_argument("run", help="run directory")
    r.set_defaults(func=_report)
    rp = sub.add_parser("replay", help="rebuild a flight from .tlog files: trajectories, sum rate, traffic, energy, costs",
                       description=_about('Rebuilds a flight from .tlog files: tracks, legs, per-slot sum rate, traffic, energy and the cost report; --serve plays it to a ground station.', 'mavtwin replay tests/fixtures/arducopter-sitl-guided-square.tlog --out runs/replay'))
    rp.add_argument("logs", nargs="+", metavar="LOG", help=".tlog file(s), or a folder of them (a fleet logged per vehicle)")
    rp.add_argument("--scenario", default="paper", help="whose users and costs to price the flight with (default: paper)")
    rp.add_argument("--json", action="store_true", help="machine-readable output")
    rp.add_argument("--out", default=None, metavar="DIR", help="write trajectory.csv, traffic.csv, slots.csv and PNGs here")
    rp.add_argument("--serve", default=None, metavar="URL", type=checked(lambda u: str(parse_url(u, ("udpout",), "--serve URL"))),
                    help="then play the vehicle frames to udpout:HOST:PORT, where a ground station listens")
    rp.add_argument("--speedup", type=positive(float), default=1.0, help="--serve time factor: 2 plays twice as fast (default: 1)")
    rp.add_argument("--to-transitions", default=None, metavar="FILE", help="write the logged slots as DQN transitions (.npz)")
    rp.set_defaults(func=_replay)
    kg = sub.add_parser("keygen", help="create a MAVLink 2 signing key file (32 random bytes, mode 0600)",
                       description=_about('Creates a MAVLink 2 signing key file (32 random bytes, mode 0600) for sim-vehicles and mavtwin --signing-key.', 'mavtwin keygen fleet.key'))
    kg.add_argument("file", help="the new key file (never overwritten)")
    kg.set_defaults(func=_keygen)
    rr = sub.add_parser("reproduce", help="run the paper's five experiments: figures 2-6, CSVs, surrogate, G, summary.md",
                       description=_about("Runs the paper's five experiments (figures 2-6, their CSVs, the surrogate, G and summary.md), decided over paired seeds; on a world scenario the world experiment follows.", 'mavtwin reproduce --quick --out runs/reproduce-quick'))
    rr.add_argument("--quick", action="store_true", help="a smoke test (under 3 minutes, 2 seeds, no verdicts)")
    rr.add_argument("--seeds", type=positive(int), default=None, metavar="N", help="train every point under seeds 0..N-1 "
                    "(default: 10; 2 with --quick); at least 2")
    rr.add_argument("--steps", type=positive(int), default=None, help="transitions per training run (default: 250000; 12800 with --quick)")
    rr.add_argument("--out", default="runs/reproduce", help="output folder (default: runs/reproduce); runs already in its "
                    "runs.jsonl are kept, so a stopped reproduce goes on where it stopped")
    rr.add_argument("--scenario", default="paper", help="packaged name or path to a .toml file (default: paper)")
    rr.add_argument("--workers", type=positive(int), default=None, help="local process pool size (default: the cores)")
    rr.add_argument("--ray", default=None, metavar="ADDRESS", help="run the sweep on this Ray cluster instead")
    rr.add_argument("--preset", default=None, metavar="NAME", help="every run starts from this DQN preset (default: the tuned "
                    "defaults)")
    rr.add_argument("--sparse-deltas", action="store_true", help="every other delta of the noise sweeps (6 per-pair, 5 "
                    "reward; the exact twin's and the paper's kept): about two thirds of the runs, every seed")
    rr.add_argument("--only", choices=("world", "world-main"), default=None, help="world: only the world experiment (K = 0..M "
                    "in the true world, calibration on and off; world.md), for a scenario whose UAVs report rates; "
                    "world-main: only its all-virtual and all-physical runs (default: the paper's experiments, then the "
                    "world experiment where there is a world)")
    rr.set_defaults(func=_reproduce)
    pl = sub.add_parser("plan", help="G's choice of (K, delta) for cost weights, beside the oracle's grid search",
                       description=_about("Prints G's choice of (K, delta) for cost weights, beside the oracle's grid search on the fitted surrogate.", 'mavtwin plan --fit runs/reproduce --eta 1.5'))
    pl.add_argument("--fit", default="runs/reproduce", help="a reproduce output folder, with its surrogate.json and g.pt (default: runs/reproduce)")
    pl.add_argument("--scenario", default="paper", help="whose weights are the defaults (default: paper)")
    add_fields(pl, Weights, unset="the scenario's")
    pl.add_argument("--json", action="store_true", help="machine-readable output")
    pl.set_defaults(func=_plan)
    mj = sub.add_parser("main", help="the main job: train, evaluate over MAVLink in the physical space, report",
                       description=_about('The main job: trains K=2 physical + 2 virtual UAVs at delta=0.8 over MAVLink, evaluates in the physical space over MAVLink, and writes the report.', 'mavtwin main --steps 300000'))
    add_fields(mj, DQNConfig, only=("scenario", "physical", "delta", "steps", "seed"), defaults=MAIN_DEFAULTS)
    _worlds_flag(mj)
    add_fields(mj, RunConfig, only=("threads",))
    mj.add_argument("--out", default="runs/main", help="run directory (default: runs/main)")
    mj.add_argument("--resume", action="store_true", help="continue an interrupted main job")
    mj.set_defaults(func=_main_job)
    return p


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return args.func(args)
    except KeyboardInterrupt:
        print("mavtwin: interrupted", file=sys.stderr)
        return 130
    except FieldError as exc:  # a flag out of its range: named as the flag
        print(f"mavtwin: error: {exc.as_flag()}", file=sys.stderr)
        return 1
    except UserError as exc:
        print(f"mavtwin: error: {exc}", file=sys.stderr)
        return 1


__all__ = ["main", "build_parser", "list_of"]
