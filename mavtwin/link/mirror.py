"""What telemetry says about a vehicle (the session's mirror), and how each message updates it.

Pure: a message and the time it arrived in, the mirror's fields out. Nothing else is known of
a vehicle than what these messages say.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from sim_vehicles.wire.dialect import mavlink as m
from sim_vehicles.wire.rate_report import ReportAssembler, is_report

from . import energy_estimate as estimate
from .energy_estimate import PowerModel


@dataclass
class Mirror:
    """What telemetry says about the vehicle; nothing else is known."""

    sysid: int | None = None
    autopilot: int | None = None
    time_boot_ms: int = -1
    ned: tuple[float, float, float] = (0.0, 0.0, 0.0)
    vel: tuple[float, float, float] = (0.0, 0.0, 0.0)
    position_ms: int = -1
    lat_deg: float = math.nan
    lon_deg: float = math.nan
    alt_m: float = math.nan
    home_alt_m: float = math.nan
    """Home's altitude AMSL (GLOBAL_POSITION_INT alt - relative_alt): PX4's takeoff wants AMSL."""
    energy_j: float = 0.0
    """The vehicle's consumed-energy counter, newest sample."""
    energy0_j: float | None = None
    """The counter at first contact (its first sample): the twin prices energy from there. None
    before the first battery sample."""
    energy_source: str = ""
    """Where ``energy_j`` comes from: "counter" (the vehicle's own), "current" (V x I), or, where
    the vehicle reports neither, an estimate (``energy_estimate``): "percentage" (the remaining
    percentage and the capacity parameter) or "model" (the airframe's power model)."""
    capacity_mah: float = math.nan
    """The battery capacity parameter, where the vehicle said it (PX4's BAT1_CAPACITY; unset: NaN)."""
    power_model: PowerModel = field(default_factory=PowerModel)
    _pct0: int = -1
    _model_ms: int = -1
    _text_id: int = 0
    power_w: float = math.nan  # battery power at the newest sample, where only V and I are reported
    power_ms: int = -1
    battery_pct: int = -1
    voltage_v: float = math.nan
    mode: int | None = None
    armed: bool = False
    last_heard: float = -math.inf
    last_text: str = ""
    """The newest warning or worse the vehicle said (an arming refusal, a failsafe)."""
    last_text_at: float = -math.inf
    """When it was said (the session's clock)."""
    seen: set = field(default_factory=set)
    reports: ReportAssembler | None = None
    """The payload's rate reports (only where the twin asked for them): the newest whole one."""
    report_dropped: str = ""
    """Why the newest rate-report chunk that made no sense was dropped ('' while none was)."""
    rebooted: bool = False
    """Its boot clock went back (``REBOOT_BACK_MS``): the vehicle restarted since first contact."""

    @property
    def report_ms(self) -> int:
        """The vehicle time of the newest whole rate report (-1: none yet)."""
        return self.reports.time_ms if self.reports is not None else -1


    @property
    def energy_estimated(self) -> bool:
        return self.energy_source in ("percentage", "model")


def battery(mir: Mirror, msg) -> None:
    """Energy from the vehicle's own counter (ArduPilot), else V x I integrated between samples
    (PX4 often reports energy_consumed -1 with a current); neither (PX4 SITL's SIH): estimated,
    from the remaining percentage where the capacity is known, else from the power model."""
    if msg.energy_consumed >= 0:
        mir.energy_j, mir.energy_source = msg.energy_consumed * 100.0, "counter"
    elif msg.current_battery >= 0 and math.isfinite(mir.voltage_v):
        if math.isfinite(mir.power_w) and mir.time_boot_ms > mir.power_ms >= 0:
            mir.energy_j += mir.power_w * (mir.time_boot_ms - mir.power_ms) / 1000.0
        mir.power_w, mir.power_ms = mir.voltage_v * msg.current_battery / 100.0, mir.time_boot_ms
        mir.energy_source = "current"
    elif msg.battery_remaining >= 0 and mir.capacity_mah > 0 and math.isfinite(mir.voltage_v):
        if mir._pct0 < 0:
            mir._pct0 = msg.battery_remaining
        mir.energy_j = estimate.from_percentage(mir._pct0, msg.battery_remaining, mir.capacity_mah, mir.voltage_v)
        mir.energy_source = "percentage"
    elif mir.energy_source != "model":
        mir.energy_source, mir._model_ms = "model", mir.time_boot_ms  # integrated on each position sample
    if mir.energy0_j is None:
        mir.energy0_j = mir.energy_j


def _model_energy(mir: Mirror, t_ms: int, vd: float) -> None:
    """The model's energy from the last sample to this one, at the last sample's motion; the
    acceleration term from the change of climb rate between them (``vd``: this sample's, down)."""
    if mir._model_ms >= 0 and t_ms > mir._model_ms:
        dt = (t_ms - mir._model_ms) / 1000.0
        mir.energy_j += estimate.model_power_w(mir.power_model, mir.armed, mir.vel, (mir.vel[2] - vd) / dt) * dt
    mir._model_ms = max(mir._model_ms, t_ms)


REBOOT_BACK_MS = 2000
"""A boot clock that goes back this far is a restart, not a late datagram."""


def update_mirror(mir: Mirror, msg, now: float) -> None:
    """Take one message from the vehicle into its mirror (``now``: the session's clock)."""
    mir.last_heard = now
    kind = msg.get_type()
    mir.seen.add(kind)
    if kind in ("LOCAL_POSITION_NED", "SYSTEM_TIME") and msg.time_boot_ms < mir.time_boot_ms - REBOOT_BACK_MS:
        mir.rebooted = True
    if kind == "LOCAL_POSITION_NED":
        if mir.energy_source == "model":  # the power of the motion up to this sample
            _model_energy(mir, msg.time_boot_ms, msg.vz)
        mir.ned, mir.vel = (msg.x, msg.y, msg.z), (msg.vx, msg.vy, msg.vz)
        mir.position_ms = max(mir.position_ms, msg.time_boot_ms)
        mir.time_boot_ms = max(mir.time_boot_ms, msg.time_boot_ms)
    elif kind == "GLOBAL_POSITION_INT":
        if msg.lat or msg.lon:
            mir.lat_deg, mir.lon_deg, mir.alt_m = msg.lat / 1e7, msg.lon / 1e7, msg.alt / 1000
            mir.home_alt_m = (msg.alt - msg.relative_alt) / 1000
        mir.time_boot_ms = max(mir.time_boot_ms, msg.time_boot_ms)
    elif kind == "BATTERY_STATUS":
        mir.voltage_v = msg.voltages[0] / 1000 if msg.voltages[0] != 65535 else math.nan
        battery(mir, msg)
        mir.battery_pct = msg.battery_remaining
    elif kind == "SYSTEM_TIME":
        mir.time_boot_ms = max(mir.time_boot_ms, msg.time_boot_ms)
    elif kind == "HEARTBEAT" and msg.get_srcComponent() == 1:
        mir.mode, mir.armed = msg.custom_mode, bool(msg.base_mode & m.MAV_MODE_FLAG_SAFETY_ARMED)
    elif kind == "STATUSTEXT" and msg.severity <= m.MAV_SEVERITY_WARNING:
        # what went wrong (not the boot's and the estimator's news); a long text comes in chunks
        # of one id (PX4's "Arming denied: ..."), the later ones appended
        chunked = getattr(msg, "id", 0) and getattr(msg, "chunk_seq", 0) and msg.id == mir._text_id
        mir.last_text = (mir.last_text + msg.text if chunked else msg.text).strip()
        mir.last_text_at = now
        mir._text_id = getattr(msg, "id", 0)
    elif kind in ("DEBUG_FLOAT_ARRAY", "TUNNEL") and mir.reports is not None and is_report(msg):
        mir.report_dropped = mir.reports.add(msg, mir.time_boot_ms) or ""
