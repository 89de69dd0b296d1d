"""Fly the same commands on a real autopilot (SITL or an aircraft) and on the simulator, and
print where they differ: the parity table.

The autopilot is already running (start SITL first, in a private network namespace: its
sockets bind every interface); this launches the simulator itself, in the autopilot's flavour
(from its heartbeat, or --sim) and at the same --speedup, then on each, one after the other:
- ``fly_sitl``'s flight: bring-up, --slots slots of --speed m/s north, home, close;
- for PX4, MAVSDK's offboard script (``mavsdk_offboard.py``: takeoff, a 5 s leg, land), with
  --mavsdk.
Each link is logged (--log DIR, else a temporary folder), and the takeoff time is read off
the log: from the NAV_TAKEOFF ACK to the first position sample 0.5 m below the altitude.
Every figure is in the vehicle's own time or its bytes, so the speedup does not enter it.

    .venv/bin/python scripts/parity.py --autopilot udpin:127.0.0.1:14550 [--sim ardupilot] [--speedup 5]
        [--sim-param-file FILE] [--json]
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "scripts"))

from fly_sitl import fly  # noqa: E402

from mavtwin.twin.launch import FleetProcess, free_udp_range  # noqa: E402
from sim_vehicles.wire.dialect import mavlink as m  # noqa: E402
from sim_vehicles.wire.tlog_read import read  # noqa: E402

ROWS = (  # key, label, unit
    ("moved_north_m", "distance flown north in the slots", "m"),
    ("home_error_m", "home error after homing", "m"),
    ("homing_s", "homing time", "s"),
    ("homing_energy_j", "homing energy", "J"),
    ("homing_traffic_b", "homing traffic", "B"),
    ("bring_up_energy_j", "bring-up energy", "J"),
    ("bring_up_traffic_b", "bring-up traffic", "B"),
    ("slot_traffic_b", "slot traffic per UAV-slot", "B"),
    ("takeoff_s", "takeoff (ACK to 0.5 m below the altitude)", "s"),
    ("energy_source", "energy", ""),
    ("lost_frames", "frames the twin counts as lost", ""),
    ("mavsdk_leg_m", "MAVSDK offboard leg", "m"),
    ("mavsdk_overshoot_m", "MAVSDK overshoot after the leg", "m"),
    ("mavsdk_takeoff_s", "MAVSDK takeoff to 0.5 m below", "s"),
)


def takeoff_s(log: Path, alt: float) -> float | None:
    """Vehicle seconds from the NAV_TAKEOFF ACK to the first LOCAL_POSITION_NED at alt - 0.5 m."""
    mav = m.MAVLink(None)
    mav.robust_parsing = True
    t_now, t_ack = None, None
    for fr in read(log).frames:
        for msg in mav.parse_buffer(fr.raw) or []:
            t = getattr(msg, "time_boot_ms", None)
            if t is not None and msg.get_srcComponent() == 1:
                t_now = t / 1000
            kind = msg.get_type()
            if kind == "COMMAND_ACK" and msg.command == m.MAV_CMD_NAV_TAKEOFF and msg.result == 0 and t_ack is None:
                t_ack = t_now
            elif kind == "LOCAL_POSITION_NED" and t_ack is not None and -msg.z >= alt - 0.5:
                return round(msg.time_boot_ms / 1000 - t_ack, 2)
    return None


def measure(url: str, slots: int, speed: float, alt: float, log: Path) -> dict:
    out = fly([url], slots, speed, alt, timeout=240.0, log_dir=str(log))
    if "error" in out:
        raise RuntimeError(f"{url}: {out['error']}")
    ph = out["costs"]
    return {"autopilot": out["autopilots"][0], "moved_north_m": out["moved_north_m"][0], "home_error_m": out["home_error_m"][0],
            "homing_s": out["homing_s"][0], "homing_energy_j": round(ph["homing"]["energy_j"]),
            "homing_traffic_b": round(ph["homing"]["traffic_bytes"]), "bring_up_energy_j": round(ph["bring_up"]["energy_j"]),
            "bring_up_traffic_b": round(ph["bring_up"]["traffic_bytes"]),
            "slot_traffic_b": round(ph["slots"]["traffic_bytes"] / slots, 1),
            "takeoff_s": takeoff_s(sorted(log.glob("*.tlog"))[0], alt),
            "energy_source": out["energy_source"][0], "lost_frames": out["staleness"]["lost_frames"][0]}


def mavsdk(url: str) -> dict:
    """MAVSDK's offboard script against ``url`` (its udpin:// form)."""
    r = subprocess.run([sys.executable, str(ROOT / "scripts" / "mavsdk_offboard.py"), "--url", url], capture_output=True,
                       text=True, timeout=400)
    last = json.loads(r.stdout.strip().splitlines()[-1])
    if "summary" not in last:
        raise RuntimeError(f"MAVSDK on {url}: {last.get('error', r.stderr[-500:])}")
    s = last["summary"]
    return {"mavsdk_leg_m": s["offboard_north_m"], "mavsdk_overshoot_m": s["offboard_overshoot_m"],
            "mavsdk_takeoff_s": s["takeoff_4_5m_s"]}


def diff(a, b) -> str:
    if isinstance(a, (int, float)) and isinstance(b, (int, float)) and a:
        return f"{100 * (b - a) / abs(a):+.1f} %"
    return "same" if a == b else "differs"


def table(ap: dict, sim: dict, speedup: float) -> str:
    lines = [f"| quantity (speedup {speedup:g}) | {ap['autopilot']} | simulator | difference |", "| --- | ---: | ---: | ---: |"]
    for key, label, unit in ROWS:
        if key in ap or key in sim:
            a, b = ap.get(key, "–"), sim.get(key, "–")
            lines.append(f"| {label}{f' ({unit})' if unit else ''} | {a} | {b} | {diff(a, b)} |")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--autopilot", required=True, help="the running autopilot's URL (udpin:127.0.0.1:14550 for ArduCopter SITL "
                   "--serial0 udpclient:127.0.0.1:14550; udpin:127.0.0.1:14540 for PX4 SITL)")
    p.add_argument("--sim", choices=("ardupilot", "px4"), default=None, help="the simulator's flavour (default: the autopilot's)")
    p.add_argument("--speedup", type=float, default=5.0, help="the autopilot's speedup; the simulator runs at it")
    p.add_argument("--sim-param-file", default=None, help="the simulator's parameters (sim-vehicles fit writes one)")
    p.add_argument("--slots", type=int, default=10)
    p.add_argument("--speed", type=float, default=2.0)
    p.add_argument("--alt", type=float, default=5.0)
    p.add_argument("--mavsdk", action="store_true", help="also MAVSDK's offboard leg (PX4): give --mavsdk-url for the autopilot")
    p.add_argument("--mavsdk-url", default="udpin://127.0.0.1:14540")
    p.add_argument("--log", default=None, metavar="DIR")
    p.add_argument("--json", action="store_true")
    a = p.parse_args(argv)
    base = Path(a.log) if a.log else Path(tempfile.mkdtemp(prefix="parity-"))
    ap = measure(a.autopilot, a.slots, a.speed, a.alt, base / "autopilot")
    flavour = a.sim or ("px4" if ap["autopilot"] == "PX4" else "ardupilot")
    extra = ["--param-file", a.sim_param_file] if a.sim_param_file else []
    sim_proc = FleetProcess(1, "--flavour", flavour, "--speedup", f"{a.speedup:g}", *extra)
    try:
        sim = measure(sim_proc.url(1), a.slots, a.speed, a.alt, base / "sim")
    finally:
        sim_proc.stop()
    sim["autopilot"] = f"sim ({flavour})"
    if a.mavsdk:
        ap |= mavsdk(a.mavsdk_url)
        port = free_udp_range(1)
        mproc = FleetProcess(1, "--flavour", flavour, "--speedup", f"{a.speedup:g}", "--out", f"udpout:127.0.0.1:{port}", *extra)
        try:
            sim |= mavsdk(f"udpin://127.0.0.1:{port}")
        finally:
            mproc.stop()
    if a.json:
        print(json.dumps({"autopilot": ap, "sim": sim, "speedup": a.speedup, "logs": str(base)}))
    else:
        print(table(ap, sim, a.speedup))
        print(f"logs: {base}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
