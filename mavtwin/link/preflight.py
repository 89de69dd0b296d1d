"""The pre-flight check of one vehicle, sans-IO: bytes in, bytes out, time as argument (the
same surface as ``VehicleSession``, so ``udp.open_link`` carries it). It only asks: one-shot
messages (REQUEST_MESSAGE) and parameters (PARAM_REQUEST_READ), never a command that moves
or modes a vehicle. ``checks`` turns what came back into go / no-go rows.

Rows: heartbeat (autopilot and mode, and not armed: an armed vehicle is someone's flight),
GPS and EKF (a 3D fix, the position estimate and the autopilot's own pre-arm check, from
SYS_STATUS and GPS_RAW_INT), battery against a reserve, the fence parameters the twin sets at
bring-up, signing, and the other parameters the twin depends on.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from mavtwin.link.autopilots import ARDUPILOT, PX4, Control, fence_params, for_autopilot, mode_name
from mavtwin.link.energy_estimate import pack_left_j
from sim_vehicles.wire.codec import FrameCodec
from sim_vehicles.wire.dialect import mavlink as m
from sim_vehicles.wire.param_encoding import decode
from sim_vehicles.wire.signing import Signing

ASKED = (m.MAVLINK_MSG_ID_SYS_STATUS, m.MAVLINK_MSG_ID_GPS_RAW_INT, m.MAVLINK_MSG_ID_BATTERY_STATUS,
         m.MAVLINK_MSG_ID_GLOBAL_POSITION_INT)
DEPENDS = {ARDUPILOT.family: ("BATT_CAPACITY", "GUID_TIMEOUT"), PX4.family: ("BAT1_CAPACITY", "COM_OF_LOSS_T")}
"""The parameters the twin reads besides the fence's: the battery's size (energy where the
vehicle reports no current), and how long a set-point holds (ArduPilot) or must stream (PX4)."""
_READY = m.MAV_SYS_STATUS_SENSOR_GPS | m.MAV_SYS_STATUS_AHRS | m.MAV_SYS_STATUS_PREARM_CHECK


@dataclass(frozen=True)
class Check:
    name: str
    go: bool
    detail: str


@dataclass
class PreflightProbe:
    name: str
    reserve_j: float
    """Energy a vehicle must hold beyond empty: the flight home from the area's far corner."""
    signing: Signing | None = None
    tries: int = 5
    msgs: dict = field(default_factory=dict)
    """The newest message of each asked-for type, by type name."""
    params: dict = field(default_factory=dict)
    """Parameter values read, by name; None once given up on (no answer)."""

    def __post_init__(self) -> None:
        self.codec = FrameCodec(255, 190, self.signing, keep_unknown=True)
        self.sysid: int | None = None
        self.control: Control = ARDUPILOT
        self._next = -math.inf
        self._rounds = 0
        self._out: list[bytes] = []

    # -- the session surface ------------------------------------------------------------
    def receive_datagram(self, data: bytes, now: float, stream: bool = False) -> int:
        got = 0
        for msg in self.codec.decode(data, stream=stream):
            if msg.get_type() == "HEARTBEAT" and msg.get_srcComponent() == 1 and self.sysid is None and msg.type != m.MAV_TYPE_GCS:
                self.sysid, self.control = msg.get_srcSystem(), for_autopilot(msg.autopilot)
            if self.sysid is None or msg.get_srcSystem() != self.sysid:
                continue
            got += 1
            kind = msg.get_type()
            if kind == "PARAM_VALUE":  # (PX4 sends an integer's bytes, ArduPilot casts it)
                self.params[msg.param_id] = decode(msg.param_value, msg.param_type, self.control.bytewise)
            elif kind != "HEARTBEAT" or msg.get_srcComponent() == 1:
                self.msgs[kind] = msg
        return got

    def datagrams_to_send(self, now: float) -> list[bytes]:
        if now >= self._next:
            self._next = now + 1.0
            self._send(m.MAVLink_heartbeat_message(m.MAV_TYPE_GCS, m.MAV_AUTOPILOT_INVALID, 0, 0, 0, m.MAV_STATE_ACTIVE))
            if self.sysid is not None and not self.complete:
                self._ask()
        out, self._out = self._out, []
        return out

    # -- asking ---------------------------------------------------------------------------
    @property
    def wanted_params(self) -> tuple[str, ...]:
        return tuple(n for n, _, _ in fence_params(self.control, 0.0, 0.0)) + DEPENDS[self.control.family]

    @property
    def complete(self) -> bool:
        """Every answer in, or asked ``tries`` times."""
        have = all(m.mavlink_map[i].msgname in self.msgs for i in ASKED) and all(n in self.params for n in self.wanted_params)
        return self.sysid is not None and (have or self._rounds >= self.tries)

    def _ask(self) -> None:
        self._rounds += 1
        for i in ASKED:
            if m.mavlink_map[i].msgname not in self.msgs:
                self._send(m.MAVLink_command_long_message(self.sysid, 1, m.MAV_CMD_REQUEST_MESSAGE, 0, i, 0, 0, 0, 0, 0, 0))
        for n in self.wanted_params:
            if n not in self.params:
                self._send(m.MAVLink_param_request_read_message(self.sysid, 1, n.encode(), -1))

    def _send(self, msg) -> None:
        self._out.append(self.codec.encode(msg))

    # -- the verdict ----------------------------------------------------------------------
    def checks(self) -> list[Check]:
        if self.sysid is None:
            refused = {r: n for r, n in self.codec.rejects.by_reason.items() if r not in ("malformed", "truncated")}
            if refused and self.signing is not None:
                return [Check("heartbeat", False, f"only frames the signing key refused: {refused} (unsigned, or another key)")]
            keyed = " With a signing key, a vehicle with another key (or none) may ignore us: check the key too." if self.signing else ""
            return [Check("heartbeat", False, "none heard: is the URL right, and the vehicle on?" + keyed)]
        return [self._heartbeat(), self._gps(), self._battery(), self._fence(), self._signing(), self._depends()]

    def _heartbeat(self) -> Check:
        hb = self.msgs["HEARTBEAT"]
        armed = bool(hb.base_mode & m.MAV_MODE_FLAG_SAFETY_ARMED)
        what = f"system {self.sysid}, {self.control.family}, in {mode_name(self.control, hb.custom_mode)}"
        return Check("heartbeat", not armed, what + (", ARMED: someone flies it" if armed else ", disarmed"))

    def _gps(self) -> Check:
        st, gps, pos = (self.msgs.get(k) for k in ("SYS_STATUS", "GPS_RAW_INT", "GLOBAL_POSITION_INT"))
        if st is None or gps is None:
            return Check("GPS and EKF", False, "no SYS_STATUS or GPS_RAW_INT answered")
        health = st.onboard_control_sensors_health  # (PX4 sets the pre-arm bit healthy without marking it present)
        fix = gps.fix_type >= m.GPS_FIX_TYPE_3D_FIX
        origin = pos is not None and (pos.lat or pos.lon)
        missing = [w for w, ok in (("a 3D fix", fix), ("the position estimate", origin), ("GPS healthy", health & m.MAV_SYS_STATUS_SENSOR_GPS),
                                   ("AHRS healthy", health & m.MAV_SYS_STATUS_AHRS),
                                   ("the pre-arm check", health & m.MAV_SYS_STATUS_PREARM_CHECK)) if not ok]
        detail = f"fix type {gps.fix_type}, {gps.satellites_visible} satellites"
        return Check("GPS and EKF", not missing, detail + (f"; not yet: {', '.join(missing)}" if missing else "; ready to arm"))

    def _battery(self) -> Check:
        b = self.msgs.get("BATTERY_STATUS")
        if b is None:
            return Check("battery", False, "no BATTERY_STATUS answered")
        cap = self.params.get(DEPENDS[self.control.family][0])
        volts = b.voltages[0] / 1000.0 if b.voltages[0] != 65535 else math.nan
        if b.battery_remaining < 0 or not math.isfinite(volts):
            return Check("battery", False, f"{volts:.2f} V; the remaining share is not reported, so the reserve cannot be checked")
        if not cap or cap <= 0:
            name = DEPENDS[self.control.family][0]
            return Check("battery", False, f"{b.battery_remaining} % at {volts:.2f} V, but {name} is unset ({cap:g}): set the "
                                           "pack's capacity so that the reserve can be checked")
        left_j = pack_left_j(b.battery_remaining, cap, volts)
        go = left_j > self.reserve_j
        return Check("battery", go, f"{b.battery_remaining} % of {cap:.0f} mAh at {volts:.2f} V: {left_j / 1000:.1f} kJ, "
                                    f"reserve {self.reserve_j / 1000:.1f} kJ" + ("" if go else ": below the reserve"))

    def _fence(self) -> Check:
        names = [n for n, _, _ in fence_params(self.control, 0.0, 0.0)]
        lacking = [n for n in names if self.params.get(n) is None]
        if lacking:
            return Check("fence", False, f"no {', '.join(lacking)}: the twin cannot set the autopilot's fence")
        return Check("fence", True, "settable (" + ", ".join(f"{n} {self.params[n]:g}" for n in names) + "); the twin sets it at bring-up")

    def _signing(self) -> Check:
        rej = self.codec.rejects.by_reason
        if self.signing is None:
            return Check("signing", True, "off (no key given): any station on the link may command the vehicle")
        bad = sum(n for r, n in rej.items() if r not in ("malformed", "truncated", "unknown_msgid", "bad_crc"))
        ok = self.codec.frames_in > 0
        return Check("signing", ok, f"{self.codec.frames_in} frames signed with the key" + (f", {bad} refused" if bad else ""))

    def _depends(self) -> Check:
        names = DEPENDS[self.control.family]
        lacking = [n for n in names if self.params.get(n) is None]
        have = ", ".join(f"{n} {self.params[n]:g}" for n in names if n not in lacking)
        return Check("parameters", not lacking, have + (f"; no {', '.join(lacking)}" if lacking else ""))
