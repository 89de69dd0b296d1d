"""The ``mavtwin`` command line's grammar. Every flag of ``train`` (and ``main``, ``evaluate``,
``plan``) is made from a config dataclass field (``flags.py``); the subcommand's name picks its
function in ``commands.HANDLERS``."""

from __future__ import annotations

import argparse
from importlib.metadata import version

from mavtwin.cli.commands import ALL_WORLDS, MAIN_DEFAULTS
from mavtwin.errors import ConfigError
from mavtwin.flags import add_fields
from sim_vehicles.wire.cli_args import OneLineParser, checked, positive
from sim_vehicles.wire.urls import parse as parse_url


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


def _physical_flag(parser) -> None:
    """--physical: K, or a K schedule (``agent/k_schedule.py``), checked as it is read."""
    from mavtwin.agent.k_schedule import KSchedule

    def physical(text: str):
        try:
            sched = KSchedule.parse(text)
        except ConfigError as exc:
            raise argparse.ArgumentTypeError(str(exc)) from None
        return sched.first if sched.constant else sched.text()

    parser.add_argument("--physical", type=physical, default=None, metavar="K|SCHEDULE",
                        help="K: UAVs without twin noise during training (the rest are virtual); or a schedule "
                        "K0@0,K1@STEP,... (a STEP may be a share of the run, 10%%), K never rising: e.g. 4@0,0@10%% flies 4 "
                        "physical UAVs for the first tenth of the run, then trains on the calibrated twin alone. Without it, "
                        "K is the number of --vehicles URLs, else 0")


def _about(text: str, example: str) -> str:
    """A subcommand's help: what it does, then an example to copy."""
    return f"{text}\n\nexample:\n  {example}"


def _demo_command(sub) -> None:
    d = sub.add_parser("demo", help="launch a simulated fleet, fly a square per vehicle, print telemetry",
                       description=_about('Launches a simulated fleet, flies a square per vehicle with pymavlink as the ground station, and prints a telemetry summary per vehicle.', 'mavtwin demo --count 4 --speedup 5'))
    d.add_argument("--count", type=int, default=4, choices=range(1, 65), metavar="N", help="vehicles (1-64)")
    d.add_argument("--base-port", type=positive(int), default=None, help="first vehicle port (default: a free range)")
    d.add_argument("--speedup", type=positive(float), default=5.0, help="simulated seconds per wall second (default: 5)")
    d.add_argument("--speed-mps", type=positive(float), default=8.0, help="leg speed, m/s (default: 8)")
    d.add_argument("--leg-s", type=positive(float), default=5.0, help="leg duration in vehicle time, s (default: 5)")
    d.add_argument("--seed", type=int, default=0, help="the fleet's sensor-noise seed (default: 0)")


def _scenario_command(sub) -> None:
    sc = sub.add_parser("scenario", help="print a scenario's constants, its static bound and the heuristic's score",
                       description=_about("Prints a scenario's constants, the start sum rate, the static-placement bound, every model-based baseline and the episode upper bound (cached on disk: a second call is quick).", 'mavtwin scenario --scenario paper-shadowed --json'))
    sc.add_argument("--scenario", default="paper", help="packaged name or path to a .toml file (default: paper)")
    sc.add_argument("--json", action="store_true", help="machine-readable output")
    sc.add_argument("--horizon", type=positive(int), default=3, help="the beam planner's horizon, slots (default: 3)")
    sc.add_argument("--beam", type=positive(int), default=16, help="the beam planner's width (default: 16)")


def _train_command(sub) -> None:
    from mavtwin.agent.config import PRESETS, DQNConfig, RunConfig

    t = sub.add_parser("train", help="train the DQN over the mixed fleet (physical UAVs over MAVLink)",
                       description=_about("Trains the DQN over the mixed fleet: K physical UAVs (MAVLink vehicles in the first worlds; a lockstep fleet is launched when --vehicles is left out) and M-K virtual ones with the twin's noise. Without --physical, K is the number of --vehicles URLs.", 'mavtwin train --physical 2 --vehicles udpout:127.0.0.1:14560,udpout:127.0.0.1:14561 --clock udpout:127.0.0.1:14559 --out runs/try'))
    t.add_argument("--preset", choices=sorted(PRESETS), default=None, help="'quality': more gradient steps per transition; 'fleet': quality with per-UAV credit and guided exploration (M >= 8); 'best-m4': fleet with shorter exploration and 6 gradient steps (M <= 4); 'fleet-imitate': fleet with a weak pull toward the heuristic's headings (M = 16); 'paper': the paper's plain DQN; flags given override it (default: tuned)")
    add_fields(t, DQNConfig, skip=("mavlink_worlds", "physical"))
    _physical_flag(t)
    _worlds_flag(t)
    add_fields(t, RunConfig)
    t.add_argument("--out", default=None, help="run directory (default: runs/<time>-K<k>-d<delta>-s<seed>)")
    t.add_argument("--resume", action="store_true", help="continue from the run directory's checkpoint")


def _evaluate_command(sub) -> None:
    from mavtwin.agent.config import RunConfig

    e = sub.add_parser("evaluate", help="fly a trained run in the physical space over MAVLink and price it",
                       description=_about("Flies a trained run's policy in the physical space: all M UAVs are MAVLink vehicles, with no noise. It needs M vehicle URLs, or launches M simulated vehicles when --vehicles is left out. Prints R, each cost term and the utility U.", 'mavtwin evaluate runs/try'))
    e.add_argument("run", help="run directory")
    add_fields(e, RunConfig, only=("vehicles", "clock", "signing_key"))
    e.add_argument("--json", action="store_true", help="every figure as one JSON line")


def _report_command(sub) -> None:
    r = sub.add_parser("report", help="write report.md, convergence.png and trajectory.png for a run",
                       description=_about('Writes RUN/report.md, convergence.png and trajectory.png for a trained (and evaluated) run.', 'mavtwin report runs/try'))
    r.add_argument("run", help="run directory")


def _replay_command(sub) -> None:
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


def _keygen_command(sub) -> None:
    kg = sub.add_parser("keygen", help="create a MAVLink 2 signing key file (32 random bytes, mode 0600)",
                       description=_about('Creates a MAVLink 2 signing key file (32 random bytes, mode 0600) for sim-vehicles and mavtwin --signing-key.', 'mavtwin keygen fleet.key'))
    kg.add_argument("file", help="the new key file (never overwritten)")


def _preflight_command(sub) -> None:
    pf = sub.add_parser("preflight", help="go / no-go per vehicle before a training run: heartbeat, GPS and EKF, battery, fence, "
                        "signing, parameters", description=_about(
                            "Asks each vehicle (never commanding it) for what a training run needs, and prints a go / no-go table: "
                            "heartbeat (autopilot, mode, disarmed), GPS and EKF, battery against the reserve to fly home from the "
                            "area's far corner, the fence parameters the twin sets, signing, and the parameters the twin reads. "
                            "Exits 1 on any no-go.", "mavtwin preflight --vehicles udpout:127.0.0.1:14560,udpout:127.0.0.1:14561"))
    pf.add_argument("--vehicles", required=True, metavar="URL[,URL...]", help="the vehicles, as train --vehicles takes them")
    pf.add_argument("--scenario", default="paper", help="packaged name or path to a .toml file: its area and height set the reserve "
                    "(default: paper)")
    pf.add_argument("--signing-key", default=None, metavar="FILE", help="MAVLink 2 signing key file: the vehicles must sign with it")
    pf.add_argument("--timeout-s", type=positive(float), default=10.0, help="wait this long for the answers (default: 10)")


def _hand_back_command(sub) -> None:
    hb = sub.add_parser("hand-back", help="give the vehicles a pilot took back to a training run that waits for them",
                       description=_about("Tells the training run in RUN_DIR that the vehicles taken out of their guided mode (by a pilot, "
                                          "another station or a failsafe) are its again: it brings them up from where they are, "
                                          "commanding the guided mode, at its next check (the run never does so on its own).",
                                          'mavtwin hand-back runs/main'))
    hb.add_argument("run_dir", help="the training run's --out folder")


def _reproduce_command(sub) -> None:
    rr = sub.add_parser("reproduce", help="run the paper's five experiments: figures 2-6, CSVs, surrogate, G, summary.md",
                       description=_about("Runs the paper's five experiments (figures 2-6, their CSVs, the surrogate, G and summary.md), decided over paired seeds; on a world scenario the world experiment follows.", 'mavtwin reproduce --quick --out runs/reproduce-quick'))
    rr.add_argument("--quick", action="store_true", help="a smoke test (under 3 minutes, 2 seeds, no verdicts)")
    rr.add_argument("--seeds", type=positive(int), default=None, metavar="N", help="train every point under seeds 0..N-1 "
                    "(default: 10; 2 with --quick); at least 2")
    rr.add_argument("--steps", type=positive(int), default=None, help="transitions per training run (default: 300000; 12800 with --quick)")
    rr.add_argument("--out", default="runs/reproduce", help="output folder (default: runs/reproduce); runs already in its "
                    "runs.jsonl are kept, so a stopped reproduce goes on where it stopped")
    rr.add_argument("--scenario", default="paper", help="packaged name or path to a .toml file (default: paper)")
    rr.add_argument("--workers", type=positive(int), default=None, help="local process pool size (default: the cores)")
    rr.add_argument("--ray", default=None, metavar="ADDRESS", help="run the sweep on this Ray cluster instead")
    rr.add_argument("--preset", default=None, metavar="NAME", help="every run starts from this DQN preset (default: best-m4; "
                    "the tuned defaults with --quick)")
    rr.add_argument("--precision", choices=("auto", "fp32", "bf16"), default=None, help="the runs' gradient steps: auto is bf16 "
                    "where the CPU multiplies it natively (AVX512-BF16, AMX), else fp32 (default: auto; fp32 on the paper scenario, "
                    "whose margin over the heuristic bf16 did not keep on every seed, and with --quick)")
    rr.add_argument("--sparse-deltas", action="store_true", help="every other delta of the noise sweeps (4 per-pair, 3 "
                    "reward; the exact twin's and the paper's kept): about two thirds of the runs, every seed")
    rr.add_argument("--only", choices=("world", "world-main", "schedules"), default=None, help="world: only the world experiment "
                    "(K = 0..M in the true world, calibration on and off; world.md), for a scenario whose UAVs report rates; "
                    "world-main: only its all-virtual and all-physical runs; schedules: K schedules that fly every UAV "
                    "physical for 5, 10, 25 or 50 %% of the run, then none, calibration on and off, against constant K "
                    "(schedules.md) (default: the paper's experiments, then the world experiment where there is a world)")


def _plan_command(sub) -> None:
    from mavtwin.model.costs import Weights

    pl = sub.add_parser("plan", help="G's choice of (K, delta) for cost weights, beside the oracle's grid search",
                       description=_about("Prints G's choice of (K, delta) for cost weights, beside the oracle's grid search on the fitted surrogate.", 'mavtwin plan --fit runs/reproduce --eta 1.5'))
    pl.add_argument("--fit", default="runs/reproduce", help="a reproduce output folder, with its surrogate.json and g.pt (default: runs/reproduce)")
    pl.add_argument("--scenario", default="paper", help="whose weights are the defaults (default: paper)")
    add_fields(pl, Weights, unset="the scenario's")
    pl.add_argument("--json", action="store_true", help="machine-readable output")


def _main_command(sub) -> None:
    from mavtwin.agent.config import DQNConfig, RunConfig

    mj = sub.add_parser("main", help="the main job: train, evaluate over MAVLink in the physical space, report",
                       description=_about('The main job: trains K=2 physical + 2 virtual UAVs at delta=0.8 over MAVLink, evaluates in the physical space over MAVLink, and writes the report.', 'mavtwin main --steps 300000'))
    add_fields(mj, DQNConfig, only=("scenario", "physical", "delta", "steps", "seed"), defaults=MAIN_DEFAULTS)
    _worlds_flag(mj)
    add_fields(mj, RunConfig, only=("threads",))
    mj.add_argument("--out", default="runs/main", help="run directory (default: runs/main)")
    mj.add_argument("--resume", action="store_true", help="continue an interrupted main job")


def build_parser() -> argparse.ArgumentParser:
    p = OneLineParser(prog="mavtwin", description="mavtwin: the digital twin and trainer of a MAVLink UAV fleet. "
                      "Each subcommand's --help has an example.")
    p.add_argument("--version", action="version", version=f"mavtwin {version('mavtwin')}")
    sub = p.add_subparsers(dest="command", required=True)
    _demo_command(sub)
    _scenario_command(sub)
    _train_command(sub)
    _evaluate_command(sub)
    _report_command(sub)
    _replay_command(sub)
    _keygen_command(sub)
    _hand_back_command(sub)
    _preflight_command(sub)
    _reproduce_command(sub)
    _plan_command(sub)
    _main_command(sub)
    return p
