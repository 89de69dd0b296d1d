"""``sim-vehicles``: host N simulated MAVLink vehicles on UDP until interrupted."""

from __future__ import annotations

import argparse
import asyncio
import json
import signal
import sys
import threading

from . import param_file
from .fleet_config import FLEET_SIZE, FleetConfig
from .geo import Home
from .impair import Impairment
from .modes import FLAVOURS
from .params import ALL_NAMES
from .server import Fleet
from .wire.cli_args import OneLineParser, list_of, positive
from .wire.errors import UserError
from .wire.signing import read_key
from .wire.spin_wait import new_loop
from .wire.urls import parse as parse_url


def parse_out(url: str) -> tuple[str, int]:
    """``udpout:HOST:PORT`` -> (host, port)."""
    u = parse_url(url, ("udpout",), "--gcs")
    return u.host, u.port


def _moved(text: str):
    """``--out``, the old name of ``--gcs``, is refused: mavtwin's ``--out`` names a directory."""
    raise argparse.ArgumentTypeError(f"--out is now --gcs (a ground station to stream to: --gcs {text}); "
                                     "mavtwin's --out names a run directory")


def _home(text: str) -> Home:
    try:
        lat, lon, alt = (float(x) for x in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"--home wants LAT,LON,ALT, got {text!r}") from None
    if not (-90 <= lat <= 90 and -180 <= lon <= 180 and -500 <= alt <= 9000):
        raise argparse.ArgumentTypeError(f"--home out of range: {text!r}")
    return Home(lat, lon, alt)


def _param(text: str) -> tuple[str, float]:
    name, sep, value = text.partition("=")
    names = ALL_NAMES
    if not sep or name not in names:
        raise argparse.ArgumentTypeError(f"--param wants NAME=VALUE with NAME one of {sorted(names)}, got {text!r}")
    try:
        return name, float(value)
    except ValueError:
        raise argparse.ArgumentTypeError(f"--param {name}: {value!r} is not a number") from None


def _impair(text: str) -> Impairment:
    try:
        return Impairment.parse(text)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def build_parser() -> argparse.ArgumentParser:
    p = OneLineParser(prog="sim-vehicles", description=__doc__.strip() + " Each vehicle answers any ground station as "
                      "ArduCopter (or PX4) SITL would; `sim-vehicles fit LOG` learns an airframe from a log.\n\nexample:\n"
                      "  sim-vehicles --count 2 --lockstep --gcs udpout:127.0.0.1:14550")
    p.add_argument("--count", type=positive(int), default=4, help="number of vehicles: system ids 1..N, and past 250 "
                   "further fleets of 250 system ids each, on the following ports (one lockstep clock for all)")
    p.add_argument("--base-port", type=positive(int), default=14560, help="vehicle k listens on P+k-1")
    p.add_argument("--host", default="127.0.0.1", help="address the vehicle sockets bind")
    p.add_argument("--gcs", dest="out", type=list_of(parse_out), action="extend", default=[], metavar="URL[,URL...]",
                   help="a ground station to stream to, unasked, as SITL's --out: udpout:HOST:PORT (comma-separated or repeated)")
    p.add_argument("--out", type=_moved, help=argparse.SUPPRESS)  # the old name: refused with the new one
    p.add_argument("--speedup", type=positive(float), default=1.0, help="simulated seconds per wall second")
    p.add_argument("--lockstep", action="store_true", help="time advances only on request (see docs/simulator.md)")
    p.add_argument("--clock-port", type=positive(int), default=None, help="lockstep simulator port (default: P-1)")
    p.add_argument("--seed", type=int, default=0, help="sensor-noise seed")
    p.add_argument("--flavour", default="ardupilot", metavar="|".join(sorted(FLAVOURS)),
                   help="which autopilot the vehicles answer as; a comma list is cycled over them (ardupilot,px4)")
    p.add_argument("--home", type=_home, default=Home(), help="LAT,LON,ALT of home (AMSL m) (default: -35.363262,149.165237,584: ArduPilot SITL's CMAC)")
    p.add_argument("--param", type=list_of(_param), action="extend", default=[], metavar="NAME=VALUE[,...]",
                   help="parameter overrides at launch (comma-separated or repeated)")
    p.add_argument("--param-file", default=None, metavar="FILE",
                   help="parameters from a file (NAME VALUE per line, as ArduPilot's .parm; `sim-vehicles fit` writes one); "
                        "names this simulator does not model are skipped, and --param wins")
    p.add_argument("--log", default=None, metavar="DIR", help="record each vehicle's frames, both ways, as DIR/vehicle-<sysid>.tlog")
    p.add_argument("--impair", type=_impair, default=Impairment(), metavar="SPEC",
                   help="lossy link on every vehicle socket, e.g. loss=0.2,delay_ms=20,jitter_ms=10,duplicate=0.01,reorder=0.05,seed=1 "
                   "(default: a clean link)")
    p.add_argument("--allow-sysid", type=list_of(positive(int)), action="extend", default=None, metavar="ID[,ID...]",
                   help="only these ground-station system ids may fly the vehicles (comma-separated or repeated) (default: whoever armed it)")
    p.add_argument("--signing-key", default=None, metavar="FILE",
                   help="MAVLink 2 signing: obey only frames signed with this key (a 0600 file; 'mavtwin keygen FILE')")
    p.add_argument("--world", default=None, metavar="SCENARIO",
                   help="host the radio world of this scenario (a packaged name or a .toml path): each vehicle's payload "
                        "component (191) reports its users' true rates when asked, as TUNNEL (compact) or DEBUG_FLOAT_ARRAY "
                        "(float), whichever is asked for (default: none)")
    p.add_argument("--spin-us", type=int, default=None, metavar="US",
                   help="lockstep: poll the sockets this long before sleeping, 0 to sleep at once "
                   "(default: $MAVTWIN_SPIN_US, else 1000); it keeps the core awake for the next advance")
    p.add_argument("--stop-on-stdin-eof", action="store_true",
                   help="stop when standard input closes: a parent that dies (even by SIGKILL) takes the fleet with it")
    return p


def _stop_on_eof(loop: asyncio.AbstractEventLoop, stop) -> None:
    def watch() -> None:
        sys.stdin.buffer.read()  # returns at EOF: the parent closed the pipe or died
        try:
            loop.call_soon_threadsafe(stop)
        except RuntimeError:  # the fleet already stopped (a signal) and its loop is closed
            pass

    threading.Thread(target=watch, name="stdin-eof", daemon=True).start()


async def _serve(cfg: FleetConfig, stop_on_eof: bool = False) -> dict:
    async with Fleet(cfg) as fleet:
        loop = asyncio.get_running_loop()
        for sig in (signal.SIGINT, signal.SIGTERM):
            loop.add_signal_handler(sig, fleet.stop)
        if stop_on_eof:
            _stop_on_eof(loop, fleet.stop)
        last = cfg.base_port + cfg.count - 1
        clock = f"; lockstep clock on {cfg.host}:{cfg.resolved_clock_port}" if cfg.lockstep else ""
        fleets = cfg.placed(cfg.count)[0] + 1
        shape = f" in {fleets} fleets of up to {FLEET_SIZE} system ids" if fleets > 1 else ""
        world = f"; measuring the world of {cfg.world}" if cfg.world else ""
        print(f"sim-vehicles: {cfg.count} {cfg.flavour} vehicles{shape} on {cfg.host}:{cfg.base_port}-{last}{clock}{world}", flush=True)
        await fleet.run()
        return fleet.summary()


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if argv[:1] == ["fit"]:  # `sim-vehicles fit LOG`: learn an airframe from its flight
        from .fit.cli import main as fit_main

        return fit_main(argv[1:])
    args = build_parser().parse_args(argv)
    try:
        key = read_key(args.signing_key) if args.signing_key else None
        params = tuple(args.param)
        if args.param_file:
            values, skipped = param_file.read(args.param_file, args.flavour)
            params = tuple(values.items()) + params  # --param comes later and wins
            print(f"sim-vehicles: {len(values)} parameters from {args.param_file}"
                  + (f" ({len(skipped)} names this simulator does not model skipped)" if skipped else ""), flush=True)
        cfg = FleetConfig(
            count=args.count, host=args.host, base_port=args.base_port, outs=tuple(args.out),
            speedup=args.speedup, lockstep=args.lockstep, clock_port=args.clock_port, seed=args.seed,
            flavour=args.flavour, home=args.home, params=params, log_dir=args.log, signing_key=key, impair=args.impair,
            allow_sysids=tuple(args.allow_sysid) if args.allow_sysid else None, spin_us=args.spin_us, world=args.world,
        )
        spin = cfg.resolved_spin_us
        with asyncio.Runner(loop_factory=lambda: new_loop(spin)) as runner:
            summary = runner.run(_serve(cfg, args.stop_on_stdin_eof))
    except (UserError, OSError) as exc:  # OSError: a port that cannot be bound
        print(f"sim-vehicles: error: {exc}", file=sys.stderr)
        return 2
    sys.stderr.write(json.dumps(summary) + "\n")  # one write: no other output can split the line
    sys.stderr.flush()
    return 0
