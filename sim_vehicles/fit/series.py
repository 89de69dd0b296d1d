"""What a flight log says, as time series on the vehicle's own clock: velocity set-points,
the estimate's position and velocity, battery power, arming and mode.

From a .tlog (both directions, as the twin, MAVProxy or QGroundControl record it): the
vehicle's LOCAL_POSITION_NED and BATTERY_STATUS, and the SET_POSITION_TARGET_LOCAL_NED that a
ground station sent it. A tlog stamps frames with the wall clock, so set-points are placed on
the vehicle's clock between the vehicle's own timed messages around them (the overall slope is
SITL's speedup, printed). From an ArduPilot dataflash .bin: GUIP (guided targets), XKF1 (the
EKF's velocity and position, core 0) and BAT, all already on the vehicle's clock.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..wire.dialect import IGNORE_POSITION, IGNORE_VELOCITY
from ..wire.dialect import mavlink as m
from ..wire.errors import BadValue
from ..wire.tlog_read import read as read_tlog


@dataclass
class Series:
    source: str
    autopilot: str = "ardupilot"
    samples: np.ndarray = field(default_factory=lambda: np.zeros((0, 7)))
    """t_s, x, y, z, vx, vy, vz: the estimate (NED)."""
    setpoints: np.ndarray = field(default_factory=lambda: np.zeros((0, 4)))
    """t_s, vx, vy, vz: velocity set-points as they were sent."""
    position_setpoints: np.ndarray = field(default_factory=lambda: np.zeros((0, 4)))
    """t_s, x, y, z: position set-points (the twin's homing)."""
    power: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    """t_s, W: battery power (volts x amps)."""
    armed: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    """t_s, 1/0: armed, from each heartbeat."""
    speedup: float = 1.0
    notes: list[str] = field(default_factory=list)


def load(path: str | Path) -> Series:
    p = Path(path)
    if not p.exists():
        raise BadValue(f"{p}: no such log")
    if p.suffix.lower() == ".bin":
        return _from_bin(p)
    return _from_tlog(p)


def _from_tlog(p: Path) -> Series:
    log = read_tlog(p)
    mav = m.MAVLink(None)
    mav.robust_parsing = True
    vehicle = None
    stamps, boots = [], []
    samples, sps, power, armed = [], [], [], []
    pending_power, psps = [], []
    for fr in log.frames:
        msgs = mav.parse_buffer(fr.raw) or []
        for msg in msgs:
            if isinstance(msg, (m.MAVLink_bad_data, m.MAVLink_unknown)):
                continue
            kind, src = msg.get_type(), msg.get_srcSystem()
            if kind == "HEARTBEAT" and msg.type != m.MAV_TYPE_GCS and msg.get_srcComponent() == 1 and vehicle is None:
                vehicle = src
                autopilot = "px4" if msg.autopilot == m.MAV_AUTOPILOT_PX4 else "ardupilot"
            if vehicle is None:
                continue
            if src == vehicle:
                t_boot = getattr(msg, "time_boot_ms", None)
                if t_boot is not None:
                    stamps.append(fr.t_us / 1e6)
                    boots.append(t_boot / 1e3)
                if kind == "LOCAL_POSITION_NED":
                    samples.append((msg.time_boot_ms / 1e3, msg.x, msg.y, msg.z, msg.vx, msg.vy, msg.vz))
                elif kind == "BATTERY_STATUS" and msg.current_battery >= 0 and msg.voltages[0] != 65535:
                    pending_power.append((fr.t_us / 1e6, msg.voltages[0] / 1000 * msg.current_battery / 100))
                elif kind == "HEARTBEAT" and msg.get_srcComponent() == 1:
                    armed.append((fr.t_us / 1e6, float(bool(msg.base_mode & m.MAV_MODE_FLAG_SAFETY_ARMED))))
            elif kind == "SET_POSITION_TARGET_LOCAL_NED" and msg.target_system == vehicle:
                if msg.type_mask & IGNORE_VELOCITY != IGNORE_VELOCITY and msg.coordinate_frame == m.MAV_FRAME_LOCAL_NED:
                    sps.append((fr.t_us / 1e6, msg.vx, msg.vy, msg.vz))
                elif msg.type_mask & IGNORE_POSITION != IGNORE_POSITION and msg.coordinate_frame == m.MAV_FRAME_LOCAL_NED:
                    psps.append((fr.t_us / 1e6, msg.x, msg.y, msg.z))
    if vehicle is None or len(samples) < 10:
        raise BadValue(f"{p}: no vehicle's LOCAL_POSITION_NED in it (a fit needs the estimate, 10 samples at least)")
    wall, boot = np.array(stamps), np.maximum.accumulate(np.array(boots))
    _, b = clock_fit(wall, boot)
    s = Series(str(p), autopilot, samples=np.array(samples), setpoints=_on_clock(sps, wall, boot),
               position_setpoints=_on_clock(psps, wall, boot), power=_on_clock(pending_power, wall, boot),
               armed=_on_clock(armed, wall, boot), speedup=b)
    s.notes.append(f"{len(log.frames)} frames; vehicle {vehicle} ({autopilot}); its clock runs {b:.2f}x the log's stamps")
    return s


def clock_fit(wall: np.ndarray, boot: np.ndarray) -> tuple[float, float]:
    """boot = a + b * wall, by least squares over the vehicle's timed messages."""
    if len(wall) < 2 or np.ptp(wall) == 0:
        return (boot[0] - wall[0], 1.0) if len(wall) else (0.0, 1.0)
    b, a = np.polyfit(wall - wall[0], boot, 1)
    return a - b * wall[0], b


def _on_clock(rows: list[tuple], wall: np.ndarray, boot: np.ndarray) -> np.ndarray:
    """Stamps -> vehicle time, piecewise between the vehicle's own timed messages: a SITL under
    load runs slower than its speedup, and not evenly (PX4 at 5x ran 4.57x here)."""
    if not rows:
        return np.zeros((0, 2))
    arr = np.array(rows, dtype=float)
    arr[:, 0] = np.interp(arr[:, 0], wall, boot)
    return arr


def _from_bin(p: Path) -> Series:
    from pymavlink import DFReader

    try:
        log = DFReader.DFReader_binary(str(p), zero_time_base=False)
    except Exception as exc:  # pymavlink raises what it likes on a bad file
        raise BadValue(f"{p}: not an ArduPilot dataflash log ({exc})") from None
    samples, sps, power, armed = [], [], [], []
    while True:
        try:
            msg = log.recv_match(type=["XKF1", "GUIP", "BAT", "ARM"])
        except Exception as exc:
            raise BadValue(f"{p}: the log is damaged ({exc})") from None
        if msg is None:
            break
        kind, t = msg.get_type(), msg.TimeUS / 1e6
        if kind == "XKF1" and getattr(msg, "C", 0) == 0:
            samples.append((t, msg.PN, msg.PE, msg.PD, msg.VN, msg.VE, msg.VD))
        elif kind == "GUIP" and getattr(msg, "Type", 1) in (1, 2):  # velocity or position-and-velocity
            sps.append((t, msg.vX, msg.vY, msg.vZ))
        elif kind == "BAT" and getattr(msg, "Inst", 0) == 0:
            power.append((t, msg.Volt * msg.Curr))
        elif kind == "ARM":
            armed.append((t, float(msg.ArmState)))
    if len(samples) < 10:
        raise BadValue(f"{p}: no EKF estimate (XKF1) in it")
    s = Series(str(p), "ardupilot", samples=np.array(samples), setpoints=np.array(sps).reshape(-1, 4),
               power=np.array(power).reshape(-1, 2), armed=np.array(armed).reshape(-1, 2))
    s.notes.append(f"dataflash: {len(samples)} XKF1, {len(sps)} GUIP, {len(power)} BAT")
    return s
