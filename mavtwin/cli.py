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

    from . import channel, motion
    from .baselines import FlyToPlacement, best_placement
    from .scenario import load

    sc = load(args.scenario)
    users = sc.user_xy()
    start = np.tile(np.asarray(sc.uavs.hangar_xy_m, dtype=float), (sc.uavs.count, 1))
    placement = best_placement(sc)
    pol = FlyToPlacement(sc, placement)
    xy, total = start.copy(), 0.0
    for _ in range(sc.episode.slots):
        xy = motion.move(xy, pol.headings(xy), sc.step_m, (sc.area.width_m, sc.area.height_m))
        total += float(channel.sum_rate_noiseless(xy, users, sc.uavs.height_m, sc.channel))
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
    d.set_defaults(run=_demo)
    sc = sub.add_parser("scenario", help="print a scenario's constants, its static bound and the heuristic's score")
    sc.add_argument("--scenario", default="paper", help="packaged name or path to a .toml file")
    sc.add_argument("--json", action="store_true", help="machine-readable output")
    sc.set_defaults(run=_scenario)
    return p


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return args.run(args)
    except (RuntimeError, TimeoutError, OSError, ValueError) as exc:
        print(f"mavtwin: error: {exc}", file=sys.stderr)
        return 1
