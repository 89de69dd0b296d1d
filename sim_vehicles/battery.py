"""Battery model: pure functions of power drawn and charge used.

A multirotor draws roughly constant hover power, plus a term growing with airspeed squared and
one with the climb rate. The defaults are ArduCopter SITL's quad (4.5 and 4.7 alike, default
copter parameters), read off its BATTERY_STATUS in tests/fixtures: 12.6 V (3S, no sag), 0 A
disarmed, 27.7 A hovering and descending (349 W), 29.0 A at 8 m/s (365 W: 0.25 W per (m/s)^2),
28.4 A climbing at 1.7 m/s (about 5 W per m/s). Other airframes set the SIM_* parameters.
"""

from __future__ import annotations

from dataclasses import dataclass

G = 9.80665


@dataclass(frozen=True, slots=True)
class BatteryParams:
    capacity_mah: float = 3300.0
    cells: int = 3
    hover_w: float = 349.0
    """Electrical power to hover, W."""
    drag_w_per_ms2: float = 0.25
    """Extra power per (m/s)^2 of horizontal speed, W."""
    climb_w_per_ms: float = 5.0
    """Extra power per m/s of climb, W."""
    idle_w: float = 0.0
    """Avionics while disarmed, W (SITL reports 0 A)."""


@dataclass(frozen=True, slots=True)
class BatteryState:
    energy_j: float = 0.0
    charge_mah: float = 0.0


def power_w(p: BatteryParams, armed: bool, speed_xy: float, climb_rate: float) -> float:
    """Electrical power for the given motion; ``climb_rate`` is positive upward (m/s)."""
    if not armed:
        return p.idle_w
    return p.hover_w + p.drag_w_per_ms2 * speed_xy * speed_xy + p.climb_w_per_ms * max(climb_rate, 0.0)


def remaining_fraction(p: BatteryParams, b: BatteryState) -> float:
    return max(0.0, 1.0 - b.charge_mah / p.capacity_mah)


def voltage_v(p: BatteryParams, b: BatteryState) -> float:
    """Open-circuit pack voltage: linear from 4.2 V/cell full to 3.5 V/cell empty."""
    return p.cells * (3.5 + 0.7 * remaining_fraction(p, b))


def drain(p: BatteryParams, b: BatteryState, power: float, dt: float) -> BatteryState:
    """Draw ``power`` W for ``dt`` s."""
    v = voltage_v(p, b)
    return BatteryState(b.energy_j + power * dt, b.charge_mah + power / v * dt / 3.6)
