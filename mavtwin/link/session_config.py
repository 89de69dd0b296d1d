"""The ground-station session's configuration (what to stream, ids, timings and retries) and
the one settled-at-altitude rule that bring-up and homing share."""

from __future__ import annotations

from dataclasses import dataclass

from mavtwin.link.mirror import Mirror
from sim_vehicles.wire.dialect import mavlink as m
from sim_vehicles.wire.rate_report import RATES


@dataclass(frozen=True)
class SessionConfig:
    takeoff_alt_m: float = 5.0
    streams_hz: tuple[tuple[int, float], ...] = (
        (m.MAVLINK_MSG_ID_LOCAL_POSITION_NED, 4.0),
        (m.MAVLINK_MSG_ID_GLOBAL_POSITION_INT, 1.0),
        (m.MAVLINK_MSG_ID_BATTERY_STATUS, 1.0),
    )
    """Messages to stream and their rates (Hz of vehicle time)."""
    gcs_sysid: int = 255
    gcs_compid: int = 190
    expect_sysid: int | None = None
    """Accept only this system id (others are counted as unknown and ignored)."""
    heartbeat_period_s: float = 1.0
    lost_after_periods: float = 3.0
    arm_timeout_s: float = 90.0
    arm_tries_to_fail: int = 3
    """Fail only after this many arm commands too: free-running at 20x, a ground station the
    host stalled for 4.5 s woke to 90 s of vehicle time gone and gave up without one try."""
    retry_s: float = 1.0
    backoff_max_s: float = 4.0
    settle_alt_m: float = 0.2
    """Settled: within this of the commanded altitude..."""
    settle_vz_mps: float = 0.2
    """...and climbing or sinking slower than this (bring-up and homing alike)."""
    setpoint_period_s: float = 0.25
    """Where set-points must stream (PX4): at least this often (a quarter of COM_OF_LOSS_T if shorter)."""
    report_users: int = 0
    """Users in each rate report (``wire.rate_report``) that the payload component streams at the
    position's rate; 0: no rate reports are asked for."""
    report_msg: int = RATES
    """The report's format, as the message id asked for: ``RATES`` (DEBUG_FLOAT_ARRAY, float32
    rates) or ``compact_report.REPORT`` (TUNNEL, quantized: ``wire.compact_report``)."""
    report_every: int = 1
    """Slots per rate report in the slots (bring-up asks at the position's rate, to see them
    come): the report stream runs at ``report_hz``, the position's rate over this."""
    backoff_start_s: float = 0.5
    """The first wait after a refused arm; it doubles up to ``backoff_max_s``."""
    disarmed_after_s: float = 2.0
    """Climbing, but disarmed on the ground for this long: arm again."""
    airborne_m: float = 0.5
    """A refused takeoff above this height is "already flying" (the first ACK was lost)."""
    fence: tuple[float, float] | None = None
    """The vehicle's own fence to set at bring-up: (radius m about home, ceiling m above home);
    None sets none (``twin.fence.fence_for`` makes it from the scenario)."""
    silent_intervals: float = 3.0
    """Ask for a stream again only after this many of its intervals without it (a new request
    restarts the stream's phase)."""

    @property
    def position_hz(self) -> float | None:
        """The rate of LOCAL_POSITION_NED, the stream the twin mirrors (None: not asked for)."""
        return dict(self.streams_hz).get(m.MAVLINK_MSG_ID_LOCAL_POSITION_NED)

    @property
    def report_hz(self) -> float:
        """The rate reports' rate in the slots: one every ``report_every`` position samples."""
        return (self.position_hz or 1.0) / self.report_every


def settled(mir: Mirror, alt_m: float, cfg: SessionConfig) -> bool:
    """At the commanded altitude and no longer climbing: where a slot may begin."""
    return abs(-mir.ned[2] - alt_m) <= cfg.settle_alt_m and abs(mir.vel[2]) < cfg.settle_vz_mps
