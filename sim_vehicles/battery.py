"""Battery model: pure functions of power drawn and charge used.

A multirotor draws roughly constant hover power, plus a term growing with airspeed
squared and the work done climbing; the numbers default to a ~1.5 kg quad on a 4S pack.
"""

from __future__ import annotations

from dataclasses import dataclass

G = 9.80665


@dataclass(frozen=True, slots=True)
class BatteryParams:
    capacity_mah: float = 5000.0
    cells: int = 4
    hover_w: float = 180.0
    """Electrical power to hover, W."""
    drag_w_per_ms2: float = 0.9
    """Extra power per (m/s)^2 of horizontal speed, W."""
    mass_kg: float = 1.5
    climb_efficiency: float = 0.5
    idle_w: float = 4.0
    """Avionics while disarmed, W."""


@dataclass(frozen=True, slots=True)
class BatteryState:
    energy_j: float = 0.0
    charge_mah: float = 0.0


def power_w(p: BatteryParams, armed: bool, speed_xy: float, climb_rate: float) -> float:
    """Electrical power for the given motion; ``climb_rate`` is positive upward (m/s)."""
    if not armed:
        return p.idle_w
    climb = max(climb_rate, 0.0) * p.mass_kg * G / p.climb_efficiency
    return p.hover_w + p.drag_w_per_ms2 * speed_xy * speed_xy + climb


def remaining_fraction(p: BatteryParams, b: BatteryState) -> float:
    return max(0.0, 1.0 - b.charge_mah / p.capacity_mah)


def voltage_v(p: BatteryParams, b: BatteryState) -> float:
    """Open-circuit pack voltage: linear from 4.2 V/cell full to 3.5 V/cell empty."""
    return p.cells * (3.5 + 0.7 * remaining_fraction(p, b))


def drain(p: BatteryParams, b: BatteryState, power: float, dt: float) -> BatteryState:
    """Draw ``power`` W for ``dt`` s."""
    v = voltage_v(p, b)
    return BatteryState(b.energy_j + power * dt, b.charge_mah + power / v * dt / 3.6)
