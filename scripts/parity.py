"""Fly the same commands on a real autopilot (SITL or an aircraft) and on the simulator, and
print where they differ: the parity table.

It launches the autopilot's SITL (--arducopter BIN or --px4 BIN) once the twin's link is open,
so the twin hears its boot whole (or takes --autopilot URL, already running), and then the
simulator the same way (streaming from its boot with --out, as SITL's serial port does), in
the autopilot's flavour (or --sim) and at the same --speedup. Run it in a private network
namespace (``unshare -rn``, then ``ip link set lo up``): SITL binds every interface. On each:
- ``fly_sitl``'s flight: bring-up, --slots slots of --speed m/s north, home, close;
- a short evaluation: ``mavtwin evaluate`` of one policy, trained here once on the twin alone
  (M = 1, --eval-slots slots an episode; K = 0, so training touches no vehicle), flown on each
  (the return R, bring-up and slot costs), unless --no-evaluate;
- MAVSDK's offboard script (``mavsdk_offboard.py``: takeoff, a 5 s leg, land), with --mavsdk.
Each link is logged (--log DIR, else a temporary folder), and the takeoff time is read off
the log: from the NAV_TAKEOFF ACK to the first position sample 0.5 m below the altitude.
Every figure is in the vehicle's own time or its bytes, so the speedup does not enter it.

    unshare -rn bash -c 'ip link set lo up && .venv/bin/python scripts/parity.py --arducopter ardupilot/build/sitl/bin/arducopter'
    unshare -rn bash -c 'ip link set lo up && .venv/bin/python scripts/parity.py --px4 PX4/build/px4_sitl_default/bin/px4 --mavsdk'
    (--speedup 5, --sim-param-file FILE, --json)
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "scripts"))

from fly_sitl import fly  # noqa: E402

from mavtwin.twin.launch import FleetProcess, free_udp_range  # noqa: E402
from sim_vehicles.fit import series  # noqa: E402
from sim_vehicles.wire.dialect import mavlink as m  # noqa: E402
from sim_vehicles.wire.tlog_read import read  # noqa: E402

EVAL_SCENARIO = 'base = "paper"\n[uavs]\ncount = 1\n[episode]\nslots = {slots}\n'
ROWS = (  # key, label, unit
    ("north_10s_m", "distance flown north, 10 s from the first set-point", "m"),
    ("moved_north_m", "distance flown north in the slots (the twin's count)", "m"),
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
    ("eval_return", "evaluation: return R (10 slots)", ""),
    ("eval_bring_up_traffic_b", "evaluation: bring-up traffic", "B"),
    ("eval_bring_up_energy_j", "evaluation: bring-up energy", "J"),
    ("eval_slot_traffic_b", "evaluation: slot traffic per UAV-slot", "B"),
    ("eval_slot_energy_j", "evaluation: slot energy per UAV-slot", "J"),
    ("eval_lost_frames", "evaluation: frames counted as lost", ""),
    ("eval_error", "evaluation: failed", ""),
    ("mavsdk_leg_m", "MAVSDK offboard leg", "m"),
    ("mavsdk_overshoot_m", "MAVSDK overshoot after the leg", "m"),
    ("mavsdk_takeoff_s", "MAVSDK takeoff to 0.5 m below", "s"),
)


def takeoff_s(log: Path, alt: float) -> float | None:
    """Vehicle seconds from the NAV_TAKEOFF ACK to alt - 0.5 m: the ACK placed on the vehicle's
    clock between the vehicle's timed messages around it, the crossing interpolated between samples."""
    mav = m.MAVLink(None)
    mav.robust_parsing = True
    wall, boot, ack_wall, track = [], [], None, []
    for fr in read(log).frames:
        for msg in mav.parse_buffer(fr.raw) or []:
            t = getattr(msg, "time_boot_ms", None)
            if t is not None and msg.get_srcComponent() == 1:
                wall.append(fr.t_us / 1e6)
                boot.append(t / 1000)
            kind = msg.get_type()
            if kind == "COMMAND_ACK" and msg.command == m.MAV_CMD_NAV_TAKEOFF and msg.result == 0 and ack_wall is None:
                ack_wall = fr.t_us / 1e6
            elif kind == "LOCAL_POSITION_NED" and ack_wall is not None:
                track.append((msg.time_boot_ms / 1000, -msg.z))
    if ack_wall is None:
        return None
    t_ack = float(np.interp(ack_wall, np.array(wall), np.maximum.accumulate(np.array(boot))))  # between the vehicle's own stamps
    goal = alt - 0.5
    for (t0, h0), (t1, h1) in zip(track, track[1:]):
        if h1 >= goal > h0:
            return round(t0 + (t1 - t0) * (goal - h0) / (h1 - h0) - t_ack, 2)
    return None


def from_log(log: Path, seconds: float) -> dict:
    """What the log says, on the vehicle's clock (set-points placed there by ``fit.series``): the
    distance north in ``seconds`` from the first velocity set-point (the twin's slot count can
    shift by one: free-running, a slot's end is the vehicle's sample, not the twin's send), and
    the homing time, first to last position set-point (the twin streams them until it is home)."""
    s = series.load(log)
    smp, sp = s.samples, s.setpoints
    moving = sp[np.abs(sp[:, 1:3]).sum(axis=1) > 0]
    out: dict = {}
    if len(moving):
        t0 = moving[0, 0]
        out["north_10s_m"] = round(float(np.interp(t0 + seconds, smp[:, 0], smp[:, 1]) - np.interp(t0, smp[:, 0], smp[:, 1])), 2)
    homing = s.position_setpoints[s.position_setpoints[:, 0] > moving[-1, 0]] if len(moving) else s.position_setpoints[:0]
    if len(homing) >= 2:  # (PX4's bring-up holds by position set-points too: those are not homing)
        out["homing_s"] = round(float(homing[-1, 0] - homing[0, 0]), 2)
    return out


def measure(url: str, slots: int, speed: float, alt: float, log: Path, launch=None) -> dict:
    out = fly([url], slots, speed, alt, timeout=240.0, log_dir=str(log), launch=launch)
    if "error" in out:
        raise RuntimeError(f"{url}: {out['error']}")
    ph = out["costs"]
    return {"autopilot": out["autopilots"][0], "moved_north_m": out["moved_north_m"][0], "home_error_m": out["home_error_m"][0],
            "homing_s": out["homing_s"][0], "homing_energy_j": round(ph["homing"]["energy_j"]),
            "homing_traffic_b": round(ph["homing"]["traffic_bytes"]), "bring_up_energy_j": round(ph["bring_up"]["energy_j"]),
            "bring_up_traffic_b": round(ph["bring_up"]["traffic_bytes"]),
            "slot_traffic_b": round(ph["slots"]["traffic_bytes"] / slots, 1),
            "takeoff_s": takeoff_s(sorted(log.glob("*.tlog"))[0], alt),
            "energy_source": out["energy_source"][0], "lost_frames": out["staleness"]["lost_frames"][0],
            **from_log(sorted(log.glob("*.tlog"))[0], float(slots))}


class Launched:
    """Processes started for one side, stopped together."""

    def __init__(self) -> None:
        self.procs: list = []

    def stop(self) -> None:
        for p in self.procs:
            if isinstance(p, FleetProcess):
                p.stop()
            else:
                p.terminate()
                try:
                    p.wait(5)
                except subprocess.TimeoutExpired:
                    p.kill()


def arducopter(binary: str, defaults: str | None, speedup: float, port: int, run_dir: Path, into: Launched):
    """ArduCopter SITL, streaming from its boot to udpin:127.0.0.1:PORT (its --serial0 udpclient)."""
    parm = defaults or str(Path(binary).resolve().parents[3] / "Tools" / "autotest" / "default_params" / "copter.parm")
    run_dir.mkdir(parents=True, exist_ok=True)

    def launch() -> None:
        into.procs.append(subprocess.Popen([binary, "--model", "quad", "--speedup", f"{speedup:g}", "--defaults", parm, "-I0",
                                            "--sysid", "1", "-w", "--serial0", f"udpclient:127.0.0.1:{port}"], cwd=run_dir,
                                           stdout=open(run_dir / "sitl.log", "w"), stderr=subprocess.STDOUT))
    return launch


def px4(binary: str, speedup: float, run_dir: Path, into: Launched):
    """PX4 SITL with the SIH quad (no other simulator): it streams to 14540 from its boot."""
    rootfs = Path(binary).resolve().parents[1] / "rootfs"
    home = run_dir / "home"
    home.mkdir(parents=True, exist_ok=True)
    for stale in rootfs.glob("parameters*.bson"):
        stale.unlink()
    env = {**os.environ, "HOME": str(home), "PX4_SIM_SPEED_FACTOR": f"{speedup:g}", "PX4_SIM_MODEL": "sihsim_quadx",
           "PX4_SIMULATOR": "sihsim"}

    def launch() -> None:
        into.procs.append(subprocess.Popen([str(Path(binary).resolve()), "-d"], cwd=rootfs, env=env,
                                           stdout=open(run_dir / "px4.log", "w"), stderr=subprocess.STDOUT))
    return launch


def simulator(flavour: str, speedup: float, port: int, extra: list[str], into: Launched):
    """The simulator, streaming from its boot to udpin:127.0.0.1:PORT (--out), as SITL does."""
    def launch() -> None:
        into.procs.append(FleetProcess(1, "--flavour", flavour, "--speedup", f"{speedup:g}", "--gcs", f"udpout:127.0.0.1:{port}", *extra))
    return launch


def mavsdk(url: str, speedup: float) -> dict:
    """MAVSDK's offboard script against ``url`` (its udpin:// form), timed in the vehicle's seconds."""
    r = subprocess.run([sys.executable, str(ROOT / "scripts" / "mavsdk_offboard.py"), "--url", url, "--speedup", f"{speedup:g}"],
                       capture_output=True,
                       text=True, timeout=400)
    last = json.loads(r.stdout.strip().splitlines()[-1])
    if "summary" not in last:
        raise RuntimeError(f"MAVSDK on {url}: {last.get('error', r.stderr[-500:])}")
    s = last["summary"]
    return {"mavsdk_leg_m": s["offboard_north_m"], "mavsdk_overshoot_m": s["offboard_overshoot_m"],
            "mavsdk_takeoff_s": s["takeoff_4_5m_s"]}


def train_policy(base: Path, slots: int) -> Path:
    """The policy both sides are evaluated with: M = 1, trained on the twin alone (seconds)."""
    scenario = base / "m1.toml"
    scenario.write_text(EVAL_SCENARIO.format(slots=slots))
    run = base / "policy"
    subprocess.run([sys.executable, "-m", "mavtwin", "train", "--scenario", str(scenario), "--steps", "2000", "--n-envs", "8",
                    "--eval-episodes", "1", "--out", str(run)], check=True, capture_output=True, text=True, timeout=300)
    return run


def _bound(port: int) -> bool:
    """Whether a UDP socket is bound to 127.0.0.1:port in this namespace (/proc/net/udp)."""
    want = f"0100007F:{port:04X}"
    return any(line.split()[1] == want for line in Path("/proc/net/udp").read_text().splitlines()[1:])


def evaluate(run: Path, url: str, launch, slots: int) -> dict:
    """``mavtwin evaluate RUN --vehicles URL``, the vehicle launched once the twin's link is bound."""
    port = int(url.rsplit(":", 1)[1])
    proc = subprocess.Popen([sys.executable, "-m", "mavtwin", "evaluate", str(run), "--vehicles", url, "--json"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + 60
        while not _bound(port) and proc.poll() is None and time.monotonic() < deadline:
            time.sleep(0.05)
        launch()
        out, err = proc.communicate(timeout=400)
    finally:
        if proc.poll() is None:
            proc.kill()
    if proc.returncode != 0:
        raise RuntimeError(f"mavtwin evaluate on {url}: {err.strip()[-500:]}")
    ev = json.loads(out.strip().splitlines()[-1])
    ph = ev["evaluation_cost_phases"]
    return {"eval_return": round(ev["return"], 1), "eval_bring_up_traffic_b": ph["bring_up"]["traffic_bytes"],
            "eval_bring_up_energy_j": round(ph["bring_up"]["energy_j"]),
            "eval_slot_traffic_b": round(ph["slots"]["traffic_bytes"] / slots, 1),
            "eval_slot_energy_j": round(ph["slots"]["energy_j"] / slots, 1), "eval_lost_frames": ev["staleness"]["lost_frames"][0],
            "eval_logs": ev["tlog_dir"]}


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
    who = p.add_mutually_exclusive_group(required=True)
    who.add_argument("--arducopter", metavar="BIN", help="launch ArduCopter SITL (build/sitl/bin/arducopter) once the link is open")
    who.add_argument("--px4", metavar="BIN", help="launch PX4 SITL, SIH quad (build/px4_sitl_default/bin/px4) once the link is open")
    who.add_argument("--autopilot", metavar="URL", help="an autopilot already running (its boot is then not seen whole)")
    p.add_argument("--arducopter-defaults", default=None, help="ArduCopter's --defaults file (default: the tree's copter.parm)")
    p.add_argument("--sim", choices=("ardupilot", "px4"), default=None, help="the simulator's flavour (default: the autopilot's)")
    p.add_argument("--speedup", type=float, default=5.0, help="the autopilot's speedup; the simulator runs at it")
    p.add_argument("--sim-param-file", default=None, help="the simulator's parameters (sim-vehicles fit writes one)")
    p.add_argument("--slots", type=int, default=10)
    p.add_argument("--speed", type=float, default=2.0)
    p.add_argument("--alt", type=float, default=5.0)
    p.add_argument("--no-evaluate", action="store_true", help="skip the short evaluation")
    p.add_argument("--eval-slots", type=int, default=10, help="slots of the evaluation's one episode")
    p.add_argument("--mavsdk", action="store_true", help="also MAVSDK's offboard script (PX4 SITL: a fresh instance is launched)")
    p.add_argument("--log", default=None, metavar="DIR")
    p.add_argument("--json", action="store_true")
    a = p.parse_args(argv)
    base = Path(a.log) if a.log else Path(tempfile.mkdtemp(prefix="parity-"))
    extra = ["--param-file", a.sim_param_file] if a.sim_param_file else []
    procs = Launched()
    try:
        if a.autopilot:
            url, launch = a.autopilot, None
        elif a.arducopter:
            port = free_udp_range(1)
            url, launch = f"udpin:127.0.0.1:{port}", arducopter(a.arducopter, a.arducopter_defaults, a.speedup, port, base / "sitl", procs)
        else:
            url, launch = "udpin:127.0.0.1:14540", px4(a.px4, a.speedup, base / "sitl", procs)
        ap = measure(url, a.slots, a.speed, a.alt, base / "autopilot", launch)
    finally:
        procs.stop()
    flavour = a.sim or ("px4" if ap["autopilot"] == "PX4" else "ardupilot")
    sim_procs = Launched()
    try:
        port = free_udp_range(1)
        sim = measure(f"udpin:127.0.0.1:{port}", a.slots, a.speed, a.alt, base / "sim", simulator(flavour, a.speedup, port, extra, sim_procs))
    finally:
        sim_procs.stop()
    sim["autopilot"] = f"sim ({flavour})"
    if not a.no_evaluate:
        run = train_policy(base, a.eval_slots)
        side = Launched()
        try:  # a side whose evaluation fails is reported so, and the rest still measured
            if a.autopilot:
                ap |= evaluate(run, a.autopilot, lambda: None, a.eval_slots)
            elif a.arducopter:
                port = free_udp_range(1)
                ap |= evaluate(run, f"udpin:127.0.0.1:{port}",
                               arducopter(a.arducopter, a.arducopter_defaults, a.speedup, port, base / "sitl-evaluate", side), a.eval_slots)
            else:
                ap |= evaluate(run, "udpin:127.0.0.1:14540", px4(a.px4, a.speedup, base / "sitl-evaluate", side), a.eval_slots)
        except RuntimeError as exc:
            ap["eval_error"] = str(exc)
        finally:
            side.stop()
        side = Launched()
        try:
            port = free_udp_range(1)
            sim |= evaluate(run, f"udpin:127.0.0.1:{port}", simulator(flavour, a.speedup, port, extra, side), a.eval_slots)
        except RuntimeError as exc:
            sim["eval_error"] = str(exc)
        finally:
            side.stop()
    if a.mavsdk:
        side = Launched()
        try:
            if a.px4:
                px4(a.px4, a.speedup, base / "sitl-mavsdk", side)()
                ap |= mavsdk("udpin://127.0.0.1:14540", a.speedup)

        finally:
            side.stop()
        side = Launched()
        try:
            port = free_udp_range(1)
            simulator(flavour, a.speedup, port, extra, side)()
            sim |= mavsdk(f"udpin://127.0.0.1:{port}", a.speedup)
        finally:
            side.stop()
    if a.json:
        from mavtwin.run.provenance import stamp  # the code and machine that measured it, as every result file

        print(json.dumps({**stamp(), "autopilot": ap, "sim": sim, "speedup": a.speedup, "logs": str(base)}))
    else:
        print(table(ap, sim, a.speedup))
        print(f"logs: {base}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
