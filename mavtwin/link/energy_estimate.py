"""Energy where a vehicle reports no counter and no current (PX4 SITL's SIH: voltage and
remaining percentage only). Pure functions; the mirror marks such energy ``estimated``.

Two estimates, in order of preference:
- the remaining percentage times the battery's capacity (the autopilot's capacity parameter,
  when set) at the pack voltage: coarse (1 % of a 3.3 Ah 3S pack is 1.5 kJ), but the vehicle's;
- else the airframe's power model over the telemetry's motion: hover power, plus a term in the
  horizontal speed squared, one in the climb rate and one in the upward acceleration, zero while
  disarmed. Its defaults are the simulator's, ArduCopter SITL's quad as fitted (355.2 W,
  0.198 W/(m/s)^2, 10.39 W per m/s, 37.15 W per m/s^2).
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class PowerModel:
    hover_w: float = 355.2
    drag_w_per_ms2: float = 0.198
    climb_w_per_ms: float = 10.39
    accel_w_per_ms2: float = 37.15
    idle_w: float = 0.0


def model_power_w(p: PowerModel, armed: bool, vel_ned: tuple[float, float, float], accel_up: float = 0.0) -> float:
    """The airframe's electrical power at this motion (NED velocity, m/s; upward acceleration, m/s^2)."""
    if not armed:
        return p.idle_w
    vn, ve, vd = vel_ned
    return max(p.idle_w, p.hover_w + p.drag_w_per_ms2 * (vn * vn + ve * ve) + p.climb_w_per_ms * max(-vd, 0.0)
               + p.accel_w_per_ms2 * accel_up)


def from_percentage(pct0: int, pct: int, capacity_mah: float, voltage_v: float) -> float:
    """Energy used between two remaining-percentage readings, J."""
    return max(0, pct0 - pct) / 100.0 * capacity_mah * 3.6 * voltage_v


def pack_left_j(pct: int, capacity_mah: float, voltage_v: float) -> float:
    """Energy left in the pack, J: the remaining share of its capacity at the pack voltage
    (NaN where the share or the capacity is unknown). The voltage sags as the pack empties,
    so this errs low, the safe side for a reserve."""
    if pct < 0 or not capacity_mah > 0:
        return float("nan")
    return capacity_mah * 3.6 * voltage_v * pct / 100.0
