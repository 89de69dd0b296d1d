"""Rebuild what a log says: the vehicles, their tracks, the commanded legs, traffic, energy.

A vehicle is a system whose component 1 sends a HEARTBEAT of a type other than GCS with a
real autopilot; every other system is ground side (ground stations, MAVProxy, the twin).
A ground frame belongs to the vehicle it targets; an untargeted one (a GCS heartbeat) to
the only vehicle of its file (a fleet logged per vehicle, as the twin does) or of the log,
else to "broadcast".
"""

from __future__ import annotations

import math
from collections import Counter
from dataclasses import dataclass, field

import numpy as np

from sim_vehicles.wire.dialect import IGNORE_ACCEL, IGNORE_POSITION
from sim_vehicles.wire.dialect import mavlink as m
from sim_vehicles.wire.rate_report import BadReport, chunk, claimed_users, is_report
from sim_vehicles.wire.tlog_read import Tlog

DECODE = {"HEARTBEAT", "LOCAL_POSITION_NED", "GLOBAL_POSITION_INT", "BATTERY_STATUS", "SYS_STATUS",
          "SET_POSITION_TARGET_LOCAL_NED", "DEBUG_FLOAT_ARRAY", "TUNNEL"}
VELOCITY_ONLY_IGNORES = IGNORE_POSITION | IGNORE_ACCEL  # a velocity set-point, whatever it says of yaw


@dataclass
class Direction:
    msgs: int = 0
    bytes: int = 0
    by_type: Counter = field(default_factory=Counter)
    bytes_by_type: Counter = field(default_factory=Counter)

    def add(self, kind: str, n: int) -> None:
        self.msgs += 1
        self.bytes += n
        self.by_type[kind] += 1
        self.bytes_by_type[kind] += n

    def as_dict(self) -> dict:
        return {"msgs": self.msgs, "bytes": self.bytes, "by_type": dict(self.by_type), "bytes_by_type": dict(self.bytes_by_type)}


@dataclass
class VehicleTrack:
    sysid: int
    pos: list = field(default_factory=list)
    """(log time s, time_boot_ms, north, east, down) from LOCAL_POSITION_NED."""
    setpoints: list = field(default_factory=list)
    """(log time s, vn, ve, vd) velocity set-points sent to it."""
    energy_hj: int = -1
    sys_status: list = field(default_factory=list)
    """(time_boot_ms of the last position, volts, amps) where the current is known."""
    boot_ms: int = 0
    reports: dict = field(default_factory=dict)
    """time_boot_ms -> (N,) the rates its payload reported then (whole reports only; see ``whole_reports``)."""
    bad_reports: int = 0
    """Rate-report chunks that made no sense (``wire.rate_report.chunk``)."""
    from_vehicle: Direction = field(default_factory=Direction)
    to_vehicle: Direction = field(default_factory=Direction)

    def energy_j(self) -> float:
        """BATTERY_STATUS's energy_consumed where reported, else the integral of V * I."""
        if self.energy_hj >= 0:
            return 100.0 * self.energy_hj
        s = np.array(self.sys_status, dtype=float).reshape(-1, 3)
        if len(s) < 2:
            return 0.0
        p = s[:, 1] * s[:, 2]
        return float(np.sum(0.5 * (p[1:] + p[:-1]) * np.diff(s[:, 0]) / 1000.0))

    def whole_reports(self) -> tuple[np.ndarray, np.ndarray]:
        """(times ms (R,), rates (R, N)) of the reports that came whole, in time order."""
        whole = sorted((t, r) for t, r in self.reports.items() if not np.isnan(r).any())
        if not whole:
            return np.zeros(0), np.zeros((0, 0))
        return np.array([t for t, _ in whole]), np.stack([r for _, r in whole])

    def add_report_chunk(self, msg) -> None:
        n = claimed_users(msg)
        try:
            t_us, first, vals = chunk(msg, n)
        except (BadReport, ValueError, OverflowError):
            self.bad_reports += 1
            return
        buf = self.reports.setdefault(t_us // 1000, np.full(n, np.nan))
        buf[first:first + len(vals)] = vals

    def path_m(self) -> float:
        p = np.array([r[2:4] for r in self.pos]).reshape(-1, 2)
        return float(np.linalg.norm(np.diff(p, axis=0), axis=1).sum()) if len(p) > 1 else 0.0


@dataclass
class Flight:
    vehicles: dict[int, VehicleTrack]
    types: Counter
    """Frames per message type, whole log."""
    broadcast: Direction
    t0: float
    """Log time of the first frame, s since the epoch."""
    duration_s: float


def rebuild(log: Tlog) -> Flight:
    mav = m.MAVLink(None)
    names = {i: c.msgname for i, c in m.mavlink_map.items()}
    decoded = []
    vehicles: dict[int, VehicleTrack] = {}
    for f in log.frames:
        kind = names[f.msgid]
        msg = mav.decode(bytearray(f.raw)) if kind in DECODE else None
        decoded.append((f, kind, msg))
        if kind == "HEARTBEAT" and f.src[1] == 1 and msg.type != m.MAV_TYPE_GCS and msg.autopilot != m.MAV_AUTOPILOT_INVALID:
            vehicles.setdefault(f.src[0], VehicleTrack(f.src[0]))
    broadcast = Direction()
    types: Counter = Counter()
    per_file: dict[int, set] = {}
    for f, _, _ in decoded:
        if f.src[0] in vehicles:
            per_file.setdefault(f.source, set()).add(f.src[0])
    sole = {src: vehicles[next(iter(ids))] for src, ids in per_file.items() if len(ids) == 1}
    only = next(iter(vehicles.values())) if len(vehicles) == 1 else None
    for f, kind, msg in decoded:
        types[kind] += 1
        t = f.t_us / 1e6
        v = vehicles.get(f.src[0])
        if v is not None:
            v.from_vehicle.add(kind, len(f.raw))
            if kind in ("LOCAL_POSITION_NED", "GLOBAL_POSITION_INT"):
                v.boot_ms = msg.time_boot_ms
            if kind == "LOCAL_POSITION_NED":
                v.pos.append((t, msg.time_boot_ms, msg.x, msg.y, msg.z))
            elif kind == "BATTERY_STATUS" and msg.energy_consumed >= 0:
                v.energy_hj = msg.energy_consumed
            elif kind == "SYS_STATUS" and msg.current_battery >= 0:
                v.sys_status.append((v.boot_ms, msg.voltage_battery / 1000, msg.current_battery / 100))
            elif kind in ("DEBUG_FLOAT_ARRAY", "TUNNEL") and is_report(msg):
                v.add_report_chunk(msg)
            continue
        if msg is None and "target_system" in m.mavlink_map[f.msgid].fieldnames:
            msg = mav.decode(bytearray(f.raw))  # a ground frame belongs to the vehicle it targets
        tgt = vehicles.get(getattr(msg, "target_system", None)) or sole.get(f.source, only)
        (tgt.to_vehicle if tgt is not None else broadcast).add(kind, len(f.raw))
        if tgt is not None and kind == "SET_POSITION_TARGET_LOCAL_NED" and msg.type_mask & VELOCITY_ONLY_IGNORES == VELOCITY_ONLY_IGNORES:
            tgt.setpoints.append((t, msg.vx, msg.vy, msg.vz))
    ts = [f.t_us for f in log.frames]
    t0 = ts[0] / 1e6 if ts else 0.0
    return Flight(dict(sorted(vehicles.items())), types, broadcast, t0, (ts[-1] - ts[0]) / 1e6 if ts else 0.0)


def legs(v: VehicleTrack, min_speed: float = 0.5) -> list[dict]:
    """Runs of the same commanded velocity (above ``min_speed``): heading, length, altitude."""
    if not v.setpoints or not v.pos:
        return []
    runs, cur = [], None
    for t, vn, ve, vd in v.setpoints:
        key = (round(vn, 1), round(ve, 1))
        if math.hypot(vn, ve) < min_speed:
            key = None
        if cur is None or cur[0] != key:
            cur = [key, t, t]
            runs.append(cur)
        cur[2] = t
    out = []
    for i, (key, t_start, _) in enumerate(runs):
        if key is None:
            continue
        t_end = runs[i + 1][1] if i + 1 < len(runs) else runs[i][2]
        a, b = _at(v, t_start), _at(v, t_end)
        out.append({"heading_deg": math.degrees(math.atan2(key[1], key[0])) % 360, "speed_mps": math.hypot(*key),
                    "length_m": float(math.hypot(b[1] - a[1], b[2] - a[2])), "duration_s": (b[0] - a[0]) / 1000,
                    "alt_m": float(-(a[3] + b[3]) / 2)})
    return out


def _at(v: VehicleTrack, t: float) -> tuple[float, float, float, float]:
    """(time_boot_ms, n, e, d) at log time t, linearly interpolated (durations in vehicle time)."""
    p = np.array([r[0] for r in v.pos])
    return tuple(float(np.interp(t, p, [r[k] for r in v.pos])) for k in (1, 2, 3, 4))
