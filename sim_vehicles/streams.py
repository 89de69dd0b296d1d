"""Telemetry stream scheduling: which message falls due when, in vehicle time (integer µs).

Rates come from SET_MESSAGE_INTERVAL (per message) or REQUEST_DATA_STREAM (per group,
mapped the way ArduPilot maps its SRx_ groups). Due times advance on a fixed grid so that a
stream's average rate is exact even when ticks arrive late.
"""

from __future__ import annotations

from .telemetry_px4 import BUILDERS as PX4_BUILDERS
from .wire.dialect import mavlink as m

HEARTBEAT = m.MAVLINK_MSG_ID_HEARTBEAT
#: Messages only the px4 flavour streams (its onboard port's extras).
PX4_ONLY = frozenset(PX4_BUILDERS) | {m.MAVLINK_MSG_ID_TIMESYNC}

#: Every periodic message a vehicle can produce.
STREAMABLE = (
    HEARTBEAT,
    m.MAVLINK_MSG_ID_SYS_STATUS,
    m.MAVLINK_MSG_ID_BATTERY_STATUS,
    m.MAVLINK_MSG_ID_GLOBAL_POSITION_INT,
    m.MAVLINK_MSG_ID_LOCAL_POSITION_NED,
    m.MAVLINK_MSG_ID_ATTITUDE,
    m.MAVLINK_MSG_ID_GPS_RAW_INT,
    m.MAVLINK_MSG_ID_HOME_POSITION,
    m.MAVLINK_MSG_ID_EXTENDED_SYS_STATE,
    m.MAVLINK_MSG_ID_SYSTEM_TIME,
    m.MAVLINK_MSG_ID_VFR_HUD,
    m.MAVLINK_MSG_ID_EKF_STATUS_REPORT,
    *PX4_ONLY,
)
#: Messages only ArduPilot sends (PX4 has no EKF_STATUS_REPORT).
ARDUPILOT_ONLY = frozenset({m.MAVLINK_MSG_ID_EKF_STATUS_REPORT})


def streamable(msg_id: int, flavour: str) -> bool:
    only = ARDUPILOT_ONLY if flavour == "px4" else PX4_ONLY
    return msg_id in STREAMABLE and msg_id not in only

GROUPS: dict[int, tuple[int, ...]] = {
    m.MAV_DATA_STREAM_EXTENDED_STATUS: (
        m.MAVLINK_MSG_ID_SYS_STATUS,
        m.MAVLINK_MSG_ID_GPS_RAW_INT,
        m.MAVLINK_MSG_ID_EXTENDED_SYS_STATE,
    ),
    m.MAV_DATA_STREAM_POSITION: (m.MAVLINK_MSG_ID_GLOBAL_POSITION_INT, m.MAVLINK_MSG_ID_LOCAL_POSITION_NED),
    m.MAV_DATA_STREAM_EXTRA1: (m.MAVLINK_MSG_ID_ATTITUDE,),
    m.MAV_DATA_STREAM_EXTRA2: (m.MAVLINK_MSG_ID_VFR_HUD,),
    m.MAV_DATA_STREAM_EXTRA3: (m.MAVLINK_MSG_ID_BATTERY_STATUS, m.MAVLINK_MSG_ID_SYSTEM_TIME, m.MAVLINK_MSG_ID_EKF_STATUS_REPORT),
}
GROUPS[m.MAV_DATA_STREAM_ALL] = tuple(i for g in list(GROUPS.values()) for i in g)

MIN_INTERVAL_US = 2_000  # 500 Hz: faster requests are clamped, as autopilots do


class StreamSchedule:
    """Per-message intervals and next due times, in µs. An absent interval means off."""

    def __init__(self, defaults_us: dict[int, int]) -> None:
        self.defaults_us = dict(defaults_us)
        self.interval_us: dict[int, int] = {}
        self._due: dict[int, int] = {}
        for msg_id, iv in defaults_us.items():
            self.set(msg_id, iv, 0)

    def set(self, msg_id: int, interval_us: int | None, now_us: int) -> None:
        if interval_us is None or interval_us <= 0:
            self.interval_us.pop(msg_id, None)
            self._due.pop(msg_id, None)
            return
        interval_us = max(int(interval_us), MIN_INTERVAL_US)
        self.interval_us[msg_id] = interval_us
        # The heartbeat keeps its phase; a newly requested stream starts one interval out.
        self._due[msg_id] = self._due.get(msg_id, now_us) if msg_id == HEARTBEAT else now_us + interval_us

    def start_at(self, start_us: int, first_us: dict[int, int] | None = None) -> None:
        """Nothing before ``start_us``: each stream falls due one interval after it (or at its
        own ``first_us``), as an autopilot whose MAVLink instance starts late in its boot."""
        for msg_id, iv in self.interval_us.items():
            self._due[msg_id] = (first_us or {}).get(msg_id, start_us + iv)

    def clone_at(self, now_us: int) -> StreamSchedule:
        """A copy whose streams keep this one's phase, each next due at its first grid point at
        or after ``now_us``: a link opened late hears the same beat as one there from boot."""
        out = StreamSchedule({})
        out.defaults_us, out.interval_us = dict(self.defaults_us), dict(self.interval_us)
        for msg_id, due in self._due.items():
            iv = self.interval_us[msg_id]
            out._due[msg_id] = due if due >= now_us else due + -(-(now_us - due) // iv) * iv
        return out

    def next_due_us(self) -> float:
        return min(self._due.values(), default=float("inf"))

    def pop_due(self, now_us: int) -> list[int]:
        """Messages due at or before ``now_us``, each once, in a fixed order; reschedules them."""
        out = []
        for msg_id, due in self._due.items():
            if due <= now_us:
                out.append(msg_id)
                iv = self.interval_us[msg_id]
                nxt = due + iv
                # A stream that fell a whole interval behind restarts instead of bursting.
                self._due[msg_id] = nxt if nxt > now_us else now_us + iv
        return out


def link_template(flavour, p, heartbeat_us: int) -> StreamSchedule:
    """The streams a new link starts with: PX4's unasked ones; ArduPilot's heartbeat alone until asked."""
    from .telemetry_px4 import ONBOARD_HZ

    defaults = {HEARTBEAT: heartbeat_us}
    if flavour.name == "px4":  # PX4 streams on its own; ArduPilot sends only heartbeats until asked
        defaults |= {k: int(1e6 / hz) for k, hz in ONBOARD_HZ.items()}
    template = StreamSchedule(defaults)
    if flavour.name == "px4":  # PX4's MAVLink instance starts 1.76 s after boot, its heartbeat about 1 s later
        template.start_at(int(p["SIM_MAVLINK_S"] * 1e6), {HEARTBEAT: int((p["SIM_MAVLINK_S"] + 1.0) * 1e6)})
    return template
