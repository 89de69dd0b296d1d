"""``mavtwin``: the twin's command line."""

from __future__ import annotations

import argparse
import sys

from . import __version__


class OneLineParser(argparse.ArgumentParser):
    def error(self, message: str):
        self.exit(2, f"{self.prog}: error: {message} (see --help)\n")


def _demo(args) -> int:
    from .demo import fly, summary_table
    from .fleet_process import FleetProcess

    with FleetProcess(args.count, "--speedup", str(args.speedup), "--seed", str(args.seed), base_port=args.base_port) as fleet:
        print(fleet.banner, flush=True)
        tracks = fly(fleet.urls, speed=args.speed, leg_s=args.leg_s)
        counters = fleet.stop()
    print(summary_table(tracks))
    sent = sum(v["bytes_out"] for v in counters.get("vehicles", []))
    got = sum(v["bytes_in"] for v in counters.get("vehicles", []))
    print(f"fleet traffic: {sent} bytes vehicle->GCS, {got} bytes GCS->vehicle")
    return 0


def _scenario(args) -> int:
    import json
    from dataclasses import asdict

    import numpy as np

    from . import channel
    from .baselines import best_placement, heuristic_return
    from .scenario import load

    sc = load(args.scenario)
    users = sc.user_xy()
    start = np.tile(np.asarray(sc.uavs.hangar_xy_m, dtype=float), (sc.uavs.count, 1))
    placement = best_placement(sc)
    total = heuristic_return(sc, placement)
    bound = placement.sum_rate * sc.episode.slots
    figures = {
        "start_sum_rate": float(channel.sum_rate_noiseless(start, users, sc.uavs.height_m, sc.channel)),
        "static_bound_per_slot": placement.sum_rate,
        "static_bound_per_user": placement.sum_rate / sc.users.count,
        "static_placement_xy_m": placement.xy.round(2).tolist(),
        "heuristic_return": total,
        "heuristic_share_of_bound": total / bound,
    }
    if args.json:
        print(json.dumps({"scenario": sc.name, **{k: asdict(getattr(sc, k)) for k in ("users", "uavs", "area", "channel", "episode", "twin", "costs")}, **figures}))
        return 0
    print(f"scenario {sc.name}: N={sc.users.count} users, M={sc.uavs.count} UAVs, {sc.area.width_m:g} x {sc.area.height_m:g} m, "
          f"h={sc.uavs.height_m:g} m, v={sc.uavs.speed_mps:g} m/s, {sc.episode.slots} slots of {sc.episode.tau_s:g} s")
    print(f"twin: noise model {sc.twin.noise_model}, delta={sc.twin.delta:g};  costs: {asdict(sc.costs)}")
    print(f"start sum rate (all at the hangar):   {figures['start_sum_rate']:9.1f} bit/s/Hz per slot")
    print(f"static-placement upper bound:         {placement.sum_rate:9.1f} per slot ({figures['static_bound_per_user']:.2f} per user)")
    print(f"fly-to-placement heuristic:           {total:9.0f} per episode = {100 * figures['heuristic_share_of_bound']:.1f} % of {sc.episode.slots} x bound")
    return 0


def _mavlink_worlds(args) -> int:
    """W: 0 with --ideal or no physical UAVs; else --mavlink-worlds (default: as many worlds
    as --vehicles names, or 1)."""
    if args.ideal or args.physical == 0:
        if args.vehicles:
            raise ValueError("--vehicles needs physical UAVs flown over MAVLink: drop --ideal, set --physical K")
        return 0
    if args.mavlink_worlds is not None:
        return args.mavlink_worlds
    n = len(args.vehicles.split(",")) if args.vehicles else args.physical
    if n % args.physical:
        raise ValueError(f"--vehicles names {n} URL(s): not a multiple of --physical {args.physical}")
    return n // args.physical


def _train(args) -> int:
    import time
    from pathlib import Path

    from .agent.dqn import DQNConfig, train

    out = Path(args.out or f"runs/{time.strftime('%Y%m%d-%H%M%S')}-K{args.physical}-d{args.noise:g}-s{args.seed}")
    overrides = dict(
        scenario=args.scenario, physical=args.physical, delta=args.noise, noise_model=args.noise_model, seed=args.seed,
        total_steps=args.steps, n_envs=args.n_envs, checkpoint_every=args.checkpoint_every,
        mavlink_worlds=_mavlink_worlds(args),
    )
    if args.head is not None:
        overrides["head"] = args.head
    if args.select_every is not None:
        overrides["select_every"] = args.select_every
    cfg = DQNConfig.preset(getattr(args, "preset", "tuned"), **overrides)
    t0 = time.monotonic()

    def progress(row):
        done = min(1.0, row["step"] / cfg.total_steps)
        bar = "#" * int(30 * done)
        sync = f" sync {row['traffic_bytes'] / 1000:8.1f} kB" if cfg.mavlink_worlds else ""
        print(f"\r[{bar:<30}] {row['step']:>9}/{cfg.total_steps} ep-return {row['sum_rate_return']:9.0f} "
              f"eps {row['epsilon']:.2f}{sync} {time.monotonic() - t0:6.1f}s", end="", file=sys.stderr, flush=True)

    vehicles = args.vehicles.split(",") if args.vehicles else None
    res = train(cfg, log=progress, run_dir=out, resume=args.resume, vehicles=vehicles, clock=args.clock,
                warm_start=args.warm_start, signing_key_file=args.signing_key, rejoin_s=args.rejoin_s,
                say=lambda text: print(f"\n{text}", file=sys.stderr, flush=True))
    print(file=sys.stderr)
    print(f"run: {out}")
    print(f"physical-space return (greedy, noiseless): {res.physical_return:.0f} = {100 * res.share_of_bound:.2f} % of "
          f"the static bound x {res.slots} slots ({res.bound_return:.0f}); {res.seconds:.1f} s")
    return 0


def _evaluate(args) -> int:
    import json

    from .evaluate import evaluate_run

    vehicles = args.vehicles.split(",") if args.vehicles else None
    res = evaluate_run(args.run, vehicles, args.clock, args.signing_key)
    if args.json:
        print(json.dumps({k: v for k, v in res.items() if k != "report"}))
    else:
        print(f"physical-space evaluation of {res['run']}: {res['slots']} slots, return {res['return']:.0f}, "
              f"average sum rate R = {res['sum_rate']:.1f} bit/s/Hz per slot")
        print(res["report"])
        st = res["staleness"]
        print(f"mirror staleness: {sum(st['stale_slots'])} of {st['slots'] * len(st['stale_slots'])} vehicle-slots without their sample "
              f"(max {max(st['max_stale_ms'], default=0)} ms behind); frames lost on the link: {sum(st['lost_frames'])}")
    return 0


def _replay(args) -> int:
    import json
    from pathlib import Path

    from .scenario import load
    from .tlog.replay import format_summary, load_logs, summarise, write_outputs

    paths = []
    for p in map(Path, args.logs):
        paths += sorted(p.glob("*.tlog")) if p.is_dir() else [p]
    if not paths:
        raise ValueError(f"no .tlog files in {', '.join(args.logs)}")
    sc = load(args.scenario)
    log = load_logs(paths)
    summary, fl, g = summarise(log, sc)
    if args.out:
        summary["files"] = [str(f) for f in write_outputs(summary, fl, g, sc, Path(args.out))]
    if args.to_transitions:
        from .tlog.slots import save_transitions, transitions

        if g is None:
            raise ValueError("the log has no position samples: no transitions to make")
        tr = transitions(g, sc)
        summary["transitions"] = {"file": str(save_transitions(tr, args.to_transitions, sc)), "count": len(tr["obs"])}
    print(json.dumps({k: v for k, v in summary.items() if k != "report"}) if args.json else format_summary(summary))
    if "transitions" in summary and not args.json:
        print(f"transitions: {summary['transitions']['count']} written to {summary['transitions']['file']}")
    if args.serve:
        from .tlog.serve import serve

        print(f"serving {args.serve} at {args.speed:g}x ...", file=sys.stderr, flush=True)
        sent = serve(log, fl, args.serve, args.speed)
        print(f"served {sent} vehicle frames", file=sys.stderr)
    return 0


def _keygen(args) -> int:
    from sim_vehicles.signing import write_key

    try:
        print(f"signing key written to {write_key(args.file)} (mode 0600): give it to sim-vehicles and mavtwin with --signing-key")
    except FileExistsError:
        raise ValueError(f"{args.file} exists: keys are never overwritten") from None
    return 0


def _reproduce(args) -> int:
    from .experiments.reproduce import reproduce

    if args.workers is not None and args.workers < 1:
        raise ValueError(f"--workers must be >= 1, got {args.workers}")
    path = reproduce(args.out, quick=args.quick, workers=args.workers, ray_address=args.ray, scenario=args.scenario,
                     log=lambda s: print(s, file=sys.stderr, flush=True))
    print(f"summary: {path}")
    return 0


def _plan(args) -> int:
    import json
    from dataclasses import replace
    from pathlib import Path

    from .planner.load import load_planner
    from .planner.oracle import grid_best
    from .planner.utility import Weights, utility
    from .scenario import load

    sc = load(args.scenario)
    sur, g, mc = load_planner(Path(args.fit))
    w = replace(Weights.of(sc.costs), **{k: v for k, v in vars(args).items() if k in Weights.__dataclass_fields__ and v is not None})
    k, d, k_relaxed = g.choose(w)
    u_g = float(utility(w.array(), sur.predict(k, d), k, d, mc, sur.m))
    best = grid_best(sur, w, mc)
    out = {"weights": vars(w), "g": {"k": k, "k_relaxed": k_relaxed, "delta": d, "utility": u_g, "performance": float(sur.predict(k, d))},
           "oracle": best, "fit": str(args.fit)}
    if args.json:
        print(json.dumps(out))
        return 0
    print(f"weights: " + ", ".join(f"{n}={v:g}" for n, v in vars(w).items()))
    print(f"G's choice:     K = {k} (relaxed {k_relaxed:.2f}), delta = {d:.3f};  predicted R {out['g']['performance']:.1f}, U = {u_g:.2f}")
    print(f"oracle (grid):  K = {best['k']}, delta = {best['delta']:.3f};  predicted R {best['performance']:.1f}, U = {best['utility']:.2f}")
    print(f"G's shortfall from the oracle: {best['utility'] - u_g:.2f}")
    return 0


def _report(args) -> int:
    from .report import write_report

    print(f"report: {write_report(args.run)}")
    return 0


def _main_job(args) -> int:
    """Train K physical + (M-K) virtual at delta, fly the policy over MAVLink, write the report."""
    import shutil
    from pathlib import Path

    out = Path(args.out)
    if out.exists() and not args.resume:
        shutil.rmtree(out)
    train_argv = ["train", "--scenario", args.scenario, "--physical", str(args.physical), "--noise", str(args.noise),
                  "--seed", str(args.seed), "--steps", str(args.steps), "--out", str(out)] + (["--resume"] if args.resume else [])
    _train(build_parser().parse_args(train_argv))
    _evaluate(argparse.Namespace(run=str(out), vehicles=None, clock=None, json=False, signing_key=None))
    _report(argparse.Namespace(run=str(out)))
    return 0


def build_parser() -> argparse.ArgumentParser:
    p = OneLineParser(prog="mavtwin", description=__doc__)
    p.add_argument("--version", action="version", version=f"mavtwin {__version__}")
    sub = p.add_subparsers(dest="command", required=True)
    d = sub.add_parser("demo", help="launch a simulated fleet, fly a square per vehicle, print telemetry")
    d.add_argument("--count", type=int, default=4, choices=range(1, 65), metavar="N", help="vehicles (1-64)")
    d.add_argument("--base-port", type=int, default=None, help="first vehicle port (default: a free range)")
    d.add_argument("--speedup", type=float, default=5.0, help="simulated seconds per wall second")
    d.add_argument("--speed", type=float, default=8.0, help="leg speed, m/s")
    d.add_argument("--leg-s", type=float, default=5.0, help="leg duration in vehicle time, s")
    d.add_argument("--seed", type=int, default=0)
    d.set_defaults(func=_demo)
    sc = sub.add_parser("scenario", help="print a scenario's constants, its static bound and the heuristic's score")
    sc.add_argument("--scenario", default="paper", help="packaged name or path to a .toml file")
    sc.add_argument("--json", action="store_true", help="machine-readable output")
    sc.set_defaults(func=_scenario)
    t = sub.add_parser("train", help="train the DQN over the mixed fleet (physical UAVs over MAVLink)")
    t.add_argument("--scenario", default="paper")
    t.add_argument("--physical", type=int, default=0, help="K: UAVs without twin noise")
    t.add_argument("--noise", type=float, default=0.8, help="delta: variance of the twin's rate noise")
    t.add_argument("--noise-model", choices=("per_pair", "reward"), default="per_pair")
    t.add_argument("--steps", type=int, default=1_000_000, help="transitions to collect")
    t.add_argument("--n-envs", type=int, default=128)
    t.add_argument("--preset", choices=("tuned", "paper"), default="tuned", help="'paper': the paper's plain DQN")
    t.add_argument("--head", choices=("factored", "joint"), default=None, help="override the preset's head")
    t.add_argument("--seed", type=int, default=0)
    t.add_argument("--out", default=None, help="run directory (default runs/<time>-K<k>-d<delta>-s<seed>)")
    t.add_argument("--resume", action="store_true", help="continue from the run directory's checkpoint")
    t.add_argument("--checkpoint-every", type=int, default=50_000, help="transitions between atomic checkpoints")
    t.add_argument("--select-every", type=int, default=None, help="transitions between snapshot-selection rollouts in the twin (0: keep the last)")
    t.add_argument("--vehicles", default=None, help="comma-separated URLs of the physical vehicles, world-major "
                   "(default: launch a lockstep sim_vehicles fleet and stop it at the end)")
    t.add_argument("--clock", default=None, help="lockstep clock URL of that fleet (omit for free-running vehicles)")
    t.add_argument("--mavlink-worlds", type=int, default=None, metavar="W",
                   help="worlds whose K physical UAVs fly over MAVLink (default: 1, or as many as --vehicles fill)")
    t.add_argument("--ideal", action="store_true", help="no MAVLink: move the physical UAVs in-process by the ideal rule")
    t.add_argument("--signing-key", default=None, metavar="FILE", help="MAVLink 2 signing with the vehicles (a launched fleet gets it too)")
    t.add_argument("--rejoin-s", type=float, default=60.0, help="after a lost vehicle, wait this long for it to come back (0: stop at once)")
    t.add_argument("--warm-start", default=None, metavar="FILE", help="put logged transitions (replay --to-transitions) in the replay buffer first")
    t.set_defaults(func=_train)
    e = sub.add_parser("evaluate", help="fly a trained run in the physical space over MAVLink and price it")
    e.add_argument("run", help="run directory")
    e.add_argument("--vehicles", default=None, help="M comma-separated vehicle URLs (default: launch a lockstep fleet)")
    e.add_argument("--clock", default=None, help="lockstep clock URL of that fleet, if any")
    e.add_argument("--signing-key", default=None, metavar="FILE", help="MAVLink 2 signing with the vehicles (a launched fleet gets it too)")
    e.add_argument("--json", action="store_true")
    e.set_defaults(func=_evaluate)
    r = sub.add_parser("report", help="write report.md, convergence.png and trajectory.png for a run")
    r.add_argument("run", help="run directory")
    r.set_defaults(func=_report)
    rp = sub.add_parser("replay", help="rebuild a flight from .tlog files: trajectories, sum rate, traffic, energy, costs")
    rp.add_argument("logs", nargs="+", metavar="LOG", help=".tlog file(s), or a folder of them (a fleet logged per vehicle)")
    rp.add_argument("--scenario", default="paper", help="whose users and costs to price the flight with")
    rp.add_argument("--json", action="store_true")
    rp.add_argument("--out", default=None, metavar="DIR", help="write trajectory.csv, traffic.csv, slots.csv and PNGs here")
    rp.add_argument("--serve", default=None, metavar="URL", help="then play the vehicle frames to udpout:HOST:PORT")
    rp.add_argument("--speed", type=float, default=1.0, help="--serve time scale (2 = twice as fast)")
    rp.add_argument("--to-transitions", default=None, metavar="FILE", help="write the logged slots as DQN transitions (.npz)")
    rp.set_defaults(func=_replay)
    kg = sub.add_parser("keygen", help="create a MAVLink 2 signing key file (32 random bytes, mode 0600)")
    kg.add_argument("file")
    kg.set_defaults(func=_keygen)
    rr = sub.add_parser("reproduce", help="run the paper's five experiments: figures 2-6, CSVs, surrogate, G, summary.md")
    rr.add_argument("--quick", action="store_true", help="a small budget that fits CI (a few minutes)")
    rr.add_argument("--out", default="runs/reproduce")
    rr.add_argument("--scenario", default="paper")
    rr.add_argument("--workers", type=int, default=None, help="local process pool size (default: the cores)")
    rr.add_argument("--ray", default=None, metavar="ADDRESS", help="run the sweep on this Ray cluster instead")
    rr.set_defaults(func=_reproduce)
    pl = sub.add_parser("plan", help="G's choice of (K, delta) for cost weights, beside the oracle's grid search")
    pl.add_argument("--fit", default="runs/reproduce", help="a reproduce output folder (surrogate.json, g.pt)")
    pl.add_argument("--scenario", default="paper", help="whose weights are the defaults")
    for name in ("eta", "alpha", "beta", "zeta", "per-kbyte", "per-kjoule"):
        pl.add_argument(f"--{name}", type=float, default=None, dest=name.replace("-", "_"))
    pl.add_argument("--json", action="store_true")
    pl.set_defaults(func=_plan)
    mj = sub.add_parser("main", help="the main job: train, evaluate over MAVLink in the physical space, report")
    mj.add_argument("--scenario", default="paper")
    mj.add_argument("--physical", type=int, default=2)
    mj.add_argument("--noise", type=float, default=0.8)
    mj.add_argument("--steps", type=int, default=1_000_000)
    mj.add_argument("--seed", type=int, default=0)
    mj.add_argument("--out", default="runs/main")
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
    except (RuntimeError, TimeoutError, OSError, ValueError, KeyError) as exc:
        print(f"mavtwin: error: {exc}", file=sys.stderr)
        return 1
