"""Fly real vehicles through the twin's link, no training: bring up, N slots north, home, land.

For checking a SITL (ArduPilot or PX4, picked from each heartbeat) or a real vehicle before
training on it: it brings every URL up as the trainer does, flies --slots slots of --speed m/s
north, flies home, lands, and prints one JSON line: what each vehicle did and what it cost.

    .venv/bin/python scripts/fly_sitl.py udpin:127.0.0.1:14540 [--slots 10] [--speed 2]
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from dataclasses import replace
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from mavtwin.link.session import LinkError  # noqa: E402
from mavtwin.model.scenario import load  # noqa: E402
from mavtwin.twin.fleet import PhysicalFleet  # noqa: E402
from mavtwin.twin.physical import session_config  # noqa: E402
from sim_vehicles.wire.dialect import mavlink as m  # noqa: E402


def pattern_velocities(pattern: str, slots: int, speed: float) -> list[tuple[float, float, float]]:
    """One velocity set-point (NED) per slot. "north": ``slots`` slots north. "fit": steps that
    excite every axis, for ``sim-vehicles fit``: north, east, a stop, up, down, south, a stop."""
    if pattern == "north":
        return [(speed, 0.0, 0.0)] * slots
    steps = [(speed, 0.0, 0.0)] * 4 + [(0.0, speed, 0.0)] * 4 + [(0.0, 0.0, 0.0)] * 3 + [(0.0, 0.0, -1.0)] * 3
    return steps + [(0.0, 0.0, 1.0)] * 3 + [(-speed, 0.0, 0.0)] * 4 + [(0.0, 0.0, 0.0)] * 3


def fly(urls: list[str], slots: int, speed: float, alt: float, timeout: float, log_dir: str | None, launch=None,
        pattern: str = "north", rate_hz: float | None = None) -> dict:
    """``launch``: called once the links are open, before bring-up (start a vehicle that streams
    from its boot to an ``udpin:`` URL here, and the twin hears that boot whole). ``rate_hz``:
    the position stream's rate (default: the trainer's, one sample a slot)."""
    t0 = time.monotonic()
    cfg = replace(session_config(load()), takeoff_alt_m=alt)  # the trainer's streams, at one sample per 1 s slot
    if rate_hz:  # the position and the battery at this rate (a flight to fit: enough samples of both)
        fast = (m.MAVLINK_MSG_ID_LOCAL_POSITION_NED, m.MAVLINK_MSG_ID_BATTERY_STATUS)
        cfg = replace(cfg, streams_hz=tuple((i, rate_hz if i in fast else hz) for i, hz in cfg.streams_hz))
    fleet = PhysicalFleet(urls, None, cfg, tau_s=1.0, log_dir=log_dir)
    if launch is not None:
        launch()
    out: dict = {"vehicles": urls}
    try:
        fleet.bring_up(timeout_s=timeout)
        out["ready_s"] = round(time.monotonic() - t0, 1)
        out["autopilots"] = [s.control.family for s in fleet.sessions]
        start = [mir.ned for mir in fleet.mirrors]
        for v in pattern_velocities(pattern, slots, speed):
            fleet.step([v] * len(urls))
        out["moved_north_m"] = [round(mir.ned[0] - s[0], 2) for mir, s in zip(fleet.mirrors, start)]
        out["guided_throughout"] = [s.mirror.mode == s.control.guided_mode for s in fleet.sessions]
        before = [mir.time_boot_ms for mir in fleet.mirrors]
        fleet.go_home(alt)
        out["homing_s"] = [round((mir.time_boot_ms - t) / 1000, 2) for mir, t in zip(fleet.mirrors, before)]  # the vehicles' time
        out["home_error_m"] = [round((mir.ned[0] ** 2 + mir.ned[1] ** 2) ** 0.5, 2) for mir in fleet.mirrors]
    except LinkError as exc:
        out["error"] = str(exc)
    finally:
        fleet.close()
    out["costs"] = fleet.cost_split()
    out["energy_unreported"] = [s.name for s in fleet.sessions if s.mirror.energy0_j is None]
    out["energy_source"] = [s.mirror.energy_source for s in fleet.sessions]  # percentage / model: estimated
    out["staleness"] = fleet.sync.staleness([s.traffic.lost for s in fleet.sessions])
    return out


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("urls", nargs="+", help="vehicle URLs (udpin:HOST:PORT, udpout:..., tcp:...)")
    p.add_argument("--slots", type=int, default=10)
    p.add_argument("--speed", type=float, default=2.0, help="m/s north in each slot")
    p.add_argument("--alt", type=float, default=5.0, help="takeoff and homing altitude, m")
    p.add_argument("--timeout", type=float, default=150.0, help="bring-up limit, s (PX4 SITL checks pass ~36 s after boot)")
    p.add_argument("--log", default=None, metavar="DIR", help="record each link as DIR/vehicle-NN.tlog")
    p.add_argument("--pattern", choices=("north", "fit"), default="north",
                   help="north: --slots slots north; fit: 24 slots of steps on every axis, a flight to fit (sim-vehicles fit)")
    p.add_argument("--rate", type=float, default=None, metavar="HZ", help="position samples a second (default: one a slot)")
    a = p.parse_args(argv)
    out = fly(a.urls, a.slots, a.speed, a.alt, a.timeout, a.log, pattern=a.pattern, rate_hz=a.rate)
    print(json.dumps(out))
    return 1 if "error" in out else 0


if __name__ == "__main__":
    sys.exit(main())
