"""Battery model: pure functions of power drawn and charge used.

A multirotor draws roughly constant hover power, plus a term growing with airspeed squared, one
with the climb rate, and one with the upward acceleration (thrust above the weight). The defaults
are ArduCopter SITL's quad (default copter parameters), fitted (``sim-vehicles fit``) to the
BATTERY_STATUS of a 4.5.2 SITL flight at 10 Hz and of tests/fixtures together: 12.6 V (3S, no
sag), 0 A disarmed, 355 W hovering (28.2 A), 0.198 W per (m/s)^2, 10.4 W per m/s of climb, 37 W
per m/s^2 of upward acceleration (32 A while a takeoff accelerates, 27 A as it brakes); 6.0 W RMS.
Other airframes set the SIM_* parameters.
"""

from __future__ import annotations

from dataclasses import dataclass

G = 9.80665


@dataclass(frozen=True, slots=True)
class BatteryParams:
    capacity_mah: float = 3300.0
    cells: int = 3
    hover_w: float = 355.2
    """Electrical power to hover, W."""
    drag_w_per_ms2: float = 0.198
    """Extra power per (m/s)^2 of horizontal speed, W."""
    climb_w_per_ms: float = 10.39
    """Extra power per m/s of climb, W."""
    accel_w_per_ms2: float = 37.15
    """Extra power per m/s^2 of upward acceleration (the thrust above the weight), W."""
    idle_w: float = 0.0
    """Avionics while disarmed, W (SITL reports 0 A)."""


@dataclass(frozen=True, slots=True)
class BatteryState:
    energy_j: float = 0.0
    charge_mah: float = 0.0


def power_w(p: BatteryParams, armed: bool, speed_xy: float, climb_rate: float, accel_up: float = 0.0) -> float:
    """Electrical power for the given motion; ``climb_rate`` (m/s) and ``accel_up`` (m/s^2) are
    positive upward. Linear in the acceleration, so over a step its term is exact from the
    step's change of climb rate alone."""
    if not armed:
        return p.idle_w
    return max(p.idle_w, p.hover_w + p.drag_w_per_ms2 * speed_xy * speed_xy + p.climb_w_per_ms * max(climb_rate, 0.0)
               + p.accel_w_per_ms2 * accel_up)


def spool_share_at(t: float, start: float, end: float) -> float:
    """The motors' share of hover power at ``t`` while they spool up: 0 before ``start``, 1 from ``end``."""
    if t <= start:
        return 0.0
    if t >= end or end <= start:
        return 1.0
    return (t - start) / (end - start)


def spool_share(t0: float, t1: float, start: float, end: float) -> float:
    """The motors' mean share of hover power over [t0, t1] while they spool up on the ground:
    0 before ``start``, rising linearly to 1 at ``end`` (exact for a step of any length)."""
    if t1 <= t0:
        return 0.0

    def area(t: float) -> float:  # the integral of the share from start to t
        if t <= start:
            return 0.0
        if t >= end or end <= start:
            return 0.5 * (end - start) + max(0.0, t - end)
        return 0.5 * (t - start) ** 2 / (end - start)
    return (area(t1) - area(t0)) / (t1 - t0)


def remaining_fraction(p: BatteryParams, b: BatteryState) -> float:
    return max(0.0, 1.0 - b.charge_mah / p.capacity_mah)


OVERDRAW_V_PER_CELL = 10.0
"""Past the capacity the voltage falls fast: 0.5 V a cell over the next 5 % of it, as a LiPo
falls off its knee..."""
FLOOR_V_PER_CELL = 3.0
"""...to where it stays (the pack is spent; what thrust remains is not modelled)."""


def voltage_v(p: BatteryParams, b: BatteryState) -> float:
    """Open-circuit pack voltage: linear from 4.2 V/cell full to 3.5 V/cell empty, then falling
    fast past the capacity to 3.0 V/cell."""
    over = max(0.0, b.charge_mah / p.capacity_mah - 1.0)
    return p.cells * max(FLOOR_V_PER_CELL, 3.5 + 0.7 * remaining_fraction(p, b) - OVERDRAW_V_PER_CELL * over)


def fresh_pack(p: BatteryParams, b: BatteryState, share: float = 1.0) -> BatteryState:
    """A new pack at ``share`` of its capacity; the energy counter goes on (it meters the flight, not the pack)."""
    return BatteryState(b.energy_j, (1.0 - share) * p.capacity_mah)


def drain(p: BatteryParams, b: BatteryState, power: float, dt: float) -> BatteryState:
    """Draw ``power`` W for ``dt`` s."""
    v = voltage_v(p, b)
    return BatteryState(b.energy_j + power * dt, b.charge_mah + power / v * dt / 3.6)
