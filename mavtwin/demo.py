"""The interim main job: launch a fleet, fly a scripted square per vehicle over MAVLink, and
summarise what the telemetry said. It drives each vehicle as a ground station would (streams,
GUIDED, arm with retry, takeoff, velocity set-points, land), timing legs on the vehicle's own
clock (time_boot_ms), not the wall clock."""

from __future__ import annotations

import math
import os
import time
from dataclasses import dataclass, field

from mavtwin.errors import UserError

os.environ.setdefault("MAVLINK20", "1")
from pymavlink import mavutil  # noqa: E402

from mavtwin.model.motion import HEADING_XY  # noqa: E402
from mavtwin.model.plane import plane_to_ne  # noqa: E402
from sim_vehicles.wire.dialect import TYPEMASK_VELOCITY, command_long  # noqa: E402

m = mavutil.mavlink
HEADINGS_NE = plane_to_ne(HEADING_XY)  # N, E, S, W as (north, east)


@dataclass
class Track:
    sysid: int
    conn: object
    phase: str = "connect"
    leg: int = 0
    leg_start_ms: int = 0
    last_pos: tuple | None = None
    distance_m: float = 0.0
    max_alt_m: float = 0.0
    energy_hj: int = 0
    remaining_pct: int = 100
    msgs_in: int = 0
    t_ms: int = 0
    events: list = field(default_factory=list)


def _cmd(t: Track, cmd: int, *p: float) -> None:
    t.conn.mav.send(command_long(t.sysid, cmd, *p))


def _handle(t: Track, msg, speed: float, leg_s: float, alt: float) -> None:
    kind = msg.get_type()
    t.msgs_in += 1
    if kind == "LOCAL_POSITION_NED":
        t.t_ms = msg.time_boot_ms
        if t.last_pos is not None:
            t.distance_m += math.dist(t.last_pos, (msg.x, msg.y, msg.z))
        t.last_pos = (msg.x, msg.y, msg.z)
        t.max_alt_m = max(t.max_alt_m, -msg.z)
        if t.phase == "landed":
            t.phase = "done"  # this sample was taken after touchdown
        if t.phase == "takeoff" and -msg.z >= alt - 0.2:
            t.phase, t.leg, t.leg_start_ms = "square", 0, msg.time_boot_ms
        if t.phase == "square":
            if msg.time_boot_ms - t.leg_start_ms >= leg_s * 1000:
                t.leg, t.leg_start_ms = t.leg + 1, msg.time_boot_ms
            if t.leg >= 4:
                t.phase = "land"
                _cmd(t, m.MAV_CMD_NAV_LAND)
            else:
                hx, hy = HEADINGS_NE[(t.leg + t.sysid - 1) % 4]
                t.conn.mav.set_position_target_local_ned_send(
                    0, t.sysid, 1, m.MAV_FRAME_LOCAL_NED, TYPEMASK_VELOCITY, 0, 0, 0, hx * speed, hy * speed, 0, 0, 0, 0, 0, 0
                )
    elif kind == "BATTERY_STATUS":
        t.energy_hj, t.remaining_pct = msg.energy_consumed, msg.battery_remaining
    elif kind == "COMMAND_ACK":
        if msg.command == m.MAV_CMD_COMPONENT_ARM_DISARM and t.phase == "arm":
            if msg.result == m.MAV_RESULT_ACCEPTED:
                t.phase = "takeoff"
                _cmd(t, m.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, 0, 0, 0, alt)  # right away: ArduCopter disarms if idle
    elif kind == "HEARTBEAT" and msg.get_srcComponent() == 1:
        if t.phase == "land" and not msg.base_mode & m.MAV_MODE_FLAG_SAFETY_ARMED:
            t.phase = "landed"  # disarmed on touchdown; report the next position sample
    elif kind == "STATUSTEXT":
        t.events.append(msg.text)


def fly(urls: list[str], speed: float = 8.0, leg_s: float = 5.0, alt: float = 5.0, timeout_s: float = 120.0) -> list[Track]:
    tracks = []
    for url in urls:
        conn = mavutil.mavlink_connection(url, source_system=255, source_component=190, dialect="ardupilotmega")
        tracks.append(Track(0, conn))
    deadline = time.monotonic() + timeout_s
    last_arm_try = 0.0
    while any(t.phase != "done" for t in tracks):
        if time.monotonic() > deadline:
            raise UserError("scripted flight did not finish: " + ", ".join(f"{t.sysid}:{t.phase}" for t in tracks))
        now = time.monotonic()
        for t in tracks:
            if t.phase == "connect":
                t.conn.mav.heartbeat_send(m.MAV_TYPE_GCS, m.MAV_AUTOPILOT_INVALID, 0, 0, 0)
            if t.phase == "arm" and now - last_arm_try > 0.5:
                _cmd(t, m.MAV_CMD_COMPONENT_ARM_DISARM, 1)  # retried until pre-arm checks pass
            while (msg := t.conn.recv_match(blocking=False)) is not None:
                if t.phase == "connect" and msg.get_type() == "HEARTBEAT" and msg.get_srcComponent() == 1:
                    t.sysid = msg.get_srcSystem()
                    for mid in (m.MAVLINK_MSG_ID_LOCAL_POSITION_NED, m.MAVLINK_MSG_ID_BATTERY_STATUS):
                        _cmd(t, m.MAV_CMD_SET_MESSAGE_INTERVAL, mid, 250_000)
                    _cmd(t, m.MAV_CMD_DO_SET_MODE, m.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, 4)
                    t.phase = "arm"
                elif t.phase != "connect":
                    _handle(t, msg, speed, leg_s, alt)
        if any(t.phase == "arm" for t in tracks) and now - last_arm_try > 0.5:
            last_arm_try = now
        time.sleep(0.005)
    for t in tracks:
        t.conn.close()
    return tracks


def summary_table(tracks: list[Track]) -> str:
    rows = ["vehicle  flown_m  max_alt_m  energy_kJ  battery_%  msgs_in  sim_time_s  final_pos_NED"]
    for t in tracks:
        x, y, z = t.last_pos or (0, 0, 0)
        rows.append(
            f"{t.sysid:>7}  {t.distance_m:7.1f}  {t.max_alt_m:9.2f}  {t.energy_hj / 10:9.1f}  {t.remaining_pct:9d}"
            f"  {t.msgs_in:7d}  {t.t_ms / 1000:10.1f}  ({x:6.1f}, {y:6.1f}, {z:5.1f})"
        )
    return "\n".join(rows)
