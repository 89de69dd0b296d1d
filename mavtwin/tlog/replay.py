"""``mavtwin replay``: one or more .tlog files -> trajectories, legs, per-slot sum rate,
traffic by type and direction, energy, the cost report; CSV and PNGs on request."""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np

from mavtwin.model import costs
from mavtwin.model.plane import ned_to_plane
from mavtwin.model.scenario import Scenario
from mavtwin.plots import figure, save, user_map
from mavtwin.tlog.flight import Flight, legs, rebuild
from mavtwin.tlog.slots import SlotGrid, grid
from sim_vehicles.wire.tlog_read import Frame, Tlog, read


def load_logs(paths: list[str | Path]) -> Tlog:
    """One log, or several (a fleet recorded per vehicle) read as one, in time order."""
    logs = [read(p) for p in paths]
    if len(logs) == 1:
        return logs[0]
    merged = Tlog(",".join(lg.path for lg in logs), sum(lg.size for lg in logs))
    merged.frames = sorted((Frame(f.offset, f.t_us, f.raw, i) for i, lg in enumerate(logs) for f in lg.frames), key=lambda f: f.t_us)
    merged.skipped = [s for lg in logs for s in lg.skipped]
    return merged


def run_pricing(paths: list[Path]) -> dict | None:
    """Where the logs are a run's training logs (``RUN/tlog/train/``): the UAV-slots that run
    measured on MAVLink and the physical UAV-slots it priced them over (its result.json), so
    replay prices the bytes by the rule ``evaluate`` uses. None for any other log."""
    import json

    for p in paths:
        p = Path(p).resolve()
        for d in p.parents:
            if (d / "result.json").is_file() and (d / "config.json").is_file():
                if (d / "tlog" / "train") not in (p, *p.parents):
                    return None
                res = json.loads((d / "result.json").read_text())
                if not res.get("training_measured_uav_slots"):
                    return None
                out = {"measured_uav_slots": int(res["training_measured_uav_slots"]),
                       "priced_uav_slots": int(res["training_physical_uav_slots"]), "run": str(d)}
                if (d / "evaluation.json").is_file():  # the run's one U: R from its physical-space evaluation
                    ev = json.loads((d / "evaluation.json").read_text())
                    out["run_utility"], out["run_sum_rate"] = ev.get("utility"), ev.get("sum_rate")
                return out
    return None


def summarise(log: Tlog, sc: Scenario, pricing: dict | None = None) -> tuple[dict, Flight, SlotGrid | None]:
    """``pricing`` (``run_pricing``): the logs are a run's training, priced per physical UAV-slot
    over all of its training data as ``evaluate`` prices it; None: the logged flight is taken
    for all the physical flying there is (one world), priced as measured, and the summary says so."""
    fl = rebuild(log)
    g = grid(fl, sc)
    vehicles = []
    for v in fl.vehicles.values():
        vehicles.append({
            "sysid": v.sysid, "position_samples": len(v.pos), "path_m": v.path_m(), "energy_j": v.energy_j(),
            "max_alt_m": float(max((-r[4] for r in v.pos), default=0.0)), "legs": legs(v),
            "from_vehicle": v.from_vehicle.as_dict(), "to_vehicle": v.to_vehicle.as_dict(),
        })
    traffic = sum(v["from_vehicle"]["bytes"] + v["to_vehicle"]["bytes"] for v in vehicles) + fl.broadcast.bytes
    energy = sum(v["energy_j"] for v in vehicles)
    r = float(g.sum_rate.mean()) if g is not None and len(g.sum_rate) else 0.0
    if pricing is not None:
        measured = {"traffic_bytes": traffic, "energy_j": energy, "uav_slots": pricing["measured_uav_slots"],
                    "priced_uav_slots": pricing["priced_uav_slots"]}
        rep = costs.report(sc.costs, r, len(vehicles), sc.twin.delta, sc.uavs.count,
                           traffic_bytes=costs.priced(traffic, pricing["measured_uav_slots"], pricing["priced_uav_slots"]),
                           energy_j=costs.priced(energy, pricing["measured_uav_slots"], pricing["priced_uav_slots"]), measured=measured)
        assumed = f"the training logs of the run {pricing['run']}, priced per physical UAV-slot as mavtwin evaluate prices it"
        if pricing.get("run_utility") is not None:
            assumed += (f"; the run's U, with R = {pricing['run_sum_rate']:.1f} from its physical-space evaluation, is "
                        f"{pricing['run_utility']:.2f} (the U above uses this log's own R)")
    else:
        rep = costs.report(sc.costs, r, len(vehicles), sc.twin.delta, sc.uavs.count, traffic_bytes=traffic, energy_j=energy)
        assumed = ("assumed: the logged flight is all the physical flying (one world, nothing to extrapolate to), priced as "
                   "measured; a run's training logs (RUN/tlog/train) are priced over the run's UAV-slots")
    out = {
        "log": log.path, "bytes": log.size, "frames": len(log.frames), "duration_s": fl.duration_s,
        "skipped": [{"offset": s.offset, "length": s.length, "reason": s.reason} for s in log.skipped],
        "types": dict(fl.types), "vehicles": vehicles, "broadcast": fl.broadcast.as_dict(),
        "slots": 0 if g is None else len(g.sum_rate), "sum_rate_mean": r,
        "reported_vehicle_slots": 0 if g is None else g.reported,
        "bad_rate_reports": sum(v.bad_reports for v in fl.vehicles.values()),
        "costs": rep.as_dict(), "report": rep.format(), "pricing": assumed,
    }
    return out, fl, g


def format_summary(s: dict) -> str:
    lines = [f"{s['log']}: {s['frames']} frames, {s['bytes']} bytes, {s['duration_s']:.1f} s of log time, "
             f"{len(s['types'])} message types"]
    for sk in s["skipped"][:20]:
        lines.append(f"  skipped {sk['length']} bytes at offset {sk['offset']}: {sk['reason']}")
    if len(s["skipped"]) > 20:
        lines.append(f"  ... and {len(s['skipped']) - 20} more skipped ranges")
    for v in s["vehicles"]:
        fv, tv = v["from_vehicle"], v["to_vehicle"]
        lines.append(f"vehicle {v['sysid']}: {v['position_samples']} positions, path {v['path_m']:.1f} m, "
                     f"max alt {v['max_alt_m']:.1f} m, energy {v['energy_j'] / 1000:.2f} kJ; "
                     f"vehicle->ground {fv['msgs']} msgs {fv['bytes']} B, ground->vehicle {tv['msgs']} msgs {tv['bytes']} B")
        for k, lg in enumerate(v["legs"], 1):
            lines.append(f"  leg {k}: heading {lg['heading_deg']:5.1f} deg at {lg['speed_mps']:.1f} m/s, "
                         f"{lg['length_m']:.1f} m in {lg['duration_s']:.1f} s, alt {lg['alt_m']:.1f} m")
    top = sorted(s["types"].items(), key=lambda kv: -kv[1])[:10]
    lines.append("top types: " + ", ".join(f"{k} {n}" for k, n in top))
    lines.append(f"{s['slots']} slots on the scenario's grid, mean sum rate {s['sum_rate_mean']:.1f} bit/s/Hz")
    if s.get("reported_vehicle_slots"):
        bad = f"; {s['bad_rate_reports']} report chunks made no sense" if s.get("bad_rate_reports") else ""
        lines.append(f"  from the vehicles' own rate reports at {s['reported_vehicle_slots']} vehicle-slots (the twin's model "
                     f"elsewhere){bad}")
    return "\n".join(lines + [s["report"], f"pricing: {s['pricing']}"])


def write_outputs(s: dict, fl: Flight, g: SlotGrid | None, sc: Scenario, out: Path) -> list[Path]:
    out.mkdir(parents=True, exist_ok=True)
    files = [out / "trajectory.csv", out / "traffic.csv", out / "slots.csv"]
    with files[0].open("w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["sysid", "log_time_s", "time_boot_ms", "north_m", "east_m", "down_m"])
        for v in fl.vehicles.values():
            w.writerows([v.sysid, round(t - fl.t0, 6), b, n, e, d] for t, b, n, e, d in v.pos)
    with files[1].open("w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["sysid", "direction", "type", "msgs", "bytes"])
        for v in s["vehicles"]:
            for direction in ("from_vehicle", "to_vehicle"):
                d = v[direction]
                w.writerows([v["sysid"], direction, k, n, d["bytes_by_type"][k]] for k, n in sorted(d["by_type"].items()))
    with files[2].open("w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["slot", "vehicle_time_s", "sum_rate"])
        if g is not None:
            w.writerows([k, round(g.t_s[k + 1], 3), r] for k, r in enumerate(g.sum_rate))
    files += _plots(fl, g, sc, out)
    return files


def _plots(fl: Flight, g: SlotGrid | None, sc: Scenario, out: Path) -> list[Path]:
    hangar = sc.hangar
    user_map(out / "trajectories.png", sc,
             {f"vehicle {v.sysid}": ned_to_plane(np.array([r[2:4] for r in v.pos]).reshape(-1, 2), hangar) for v in fl.vehicles.values()},
             "Logged trajectories over the user map (home = hangar)")
    fig, ax = figure(7, 3.5)
    if g is not None and len(g.sum_rate):
        ax.plot(g.t_s[1:] - g.t_s[0], g.sum_rate, lw=1)
    ax.set_xlabel("vehicle time since the first set-point (s)")
    ax.set_ylabel("sum rate (bit/s/Hz)")
    ax.set_title(f"Per-slot sum rate of the logged positions ({sc.name} users)")
    save(fig, out / "sum_rate.png")
    return [out / "trajectories.png", out / "sum_rate.png"]


__all__ = ["load_logs", "summarise", "format_summary", "write_outputs"]
