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
    return p


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return args.run(args)
    except (RuntimeError, TimeoutError, OSError) as exc:
        print(f"mavtwin: error: {exc}", file=sys.stderr)
        return 1
