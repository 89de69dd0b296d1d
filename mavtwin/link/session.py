"""A sans-IO ground-station session with one vehicle: bytes in, bytes out, time as argument.

It brings the vehicle up the way real autopilots need:
HEARTBEAT -> streams (SET_MESSAGE_INTERVAL, REQUEST_DATA_STREAM fallback, confirmed by
arrival) -> GUIDED (confirmed by heartbeat) -> arm, retried with bounded back-off while
pre-arm checks fail -> takeoff right after the arm ACK -> climb -> READY; then it mirrors
telemetry and sends velocity set-points. A PX4 vehicle (``autopilots.PX4``, picked from its
heartbeat) goes arm -> takeoff -> climb -> OFFBOARD instead, with its set-point streaming
from before the switch. Rate reports, once seen to come, are off until the first slot.
``now`` is the driver's clock in seconds: lockstep time, or the vehicle's clock when free-running.
"""

from __future__ import annotations

import math
from collections import Counter
from typing import Callable

from mavtwin.link.autopilots import ARDUPILOT, DATA_STREAM_GROUP, Control, fence_params, for_autopilot, setpoint_period_s, takeoff_params
from mavtwin.link.fence_setup import FenceSetup
from mavtwin.link.mirror import Mirror, update_mirror
from mavtwin.link.phases import STEERING, Phase, status_line, who_took
from mavtwin.link.session_config import SessionConfig, settled
from mavtwin.link.traffic import Traffic
from sim_vehicles.wire.codec import FrameCodec
from sim_vehicles.wire.dialect import (
    MSG_ID_CURRENT_EVENT_SEQUENCE,
    MSG_ID_EVENT,
    MSG_ID_REQUEST_EVENT,
    MSG_ID_RESPONSE_EVENT_ERROR,
    TYPEMASK_POSITION,
    TYPEMASK_VELOCITY,
    command_long,
)
from sim_vehicles.wire.dialect import mavlink as m
from sim_vehicles.wire.errors import UserError
from sim_vehicles.wire.rate_report import RATE_COMPID, ReportAssembler
from sim_vehicles.wire.signing import Signing

#: Never switched off: the protocol's own messages, not telemetry streams.
EVENTS = frozenset({MSG_ID_EVENT, MSG_ID_CURRENT_EVENT_SEQUENCE, MSG_ID_REQUEST_EVENT, MSG_ID_RESPONSE_EVENT_ERROR})
"""The events protocol (EVENT, CURRENT_EVENT_SEQUENCE, ...): PX4 sends them as news, not as
streams, so they cannot be switched off; they are counted, never argued with."""
NEVER_QUIET = frozenset({"HEARTBEAT", "COMMAND_ACK", "STATUSTEXT", "PARAM_VALUE", "AUTOPILOT_VERSION", "MISSION_COUNT",
                         "FILE_TRANSFER_PROTOCOL", "PROTOCOL_VERSION", "MISSION_ACK"})
AUTOPILOT = m.MAV_COMP_ID_AUTOPILOT1


class LinkError(UserError, RuntimeError):
    """A vehicle could not be brought up or was lost; the message says which and why."""


class VehicleSession:
    def __init__(self, cfg: SessionConfig = SessionConfig(), name: str = "vehicle", signing: Signing | None = None) -> None:
        self.cfg = cfg
        self.name = name
        self.codec = FrameCodec(cfg.gcs_sysid, cfg.gcs_compid, signing, keep_unknown=True)
        self.traffic = Traffic()
        self.mirror = Mirror()
        self.phase = Phase.HEARTBEAT
        self.error = ""
        self._out: list[bytes] = []
        self._next_hb = -math.inf
        self._next_try = -math.inf
        self._backoff = cfg.backoff_start_s
        self._phase_since = 0.0
        self._requested: dict[int, float] = {}
        self.arm_attempts = 0
        self._arm_tries = 0  # since this entry into ARM
        self.control: Control = ARDUPILOT
        """How this vehicle is flown, from its first heartbeat."""
        self._sp = None
        self._loss_s = math.nan
        self._quieted: set[str] = set()
        self._wanted = {m.mavlink_map[i].msgname for i, _ in self._streams}
        if cfg.report_users:
            self.mirror.reports = ReportAssembler(cfg.report_users)
        self._report = m.mavlink_map[cfg.report_msg].msgname if cfg.report_users else None
        self._reports_off = False
        self.acks: Counter = Counter()
        """COMMAND_ACKs addressed to us, by command: what a driver waits on."""
        self.sent: Counter = Counter()
        """COMMAND_LONGs sent, by command."""
        self._given_up: Counter = Counter()
        self._fallback = False
        self.fence: FenceSetup | None = None
        """The fence being set, then set (``fence.read_back()``); None: none asked for."""
        self.taken_by = ""
        """Who took it, as far as the vehicle says: the mode it is in, and its last text."""
        self.withheld = 0
        """Set-points and steering commands not sent because the vehicle was taken."""
        self._handed = False
        self.on_frame: Callable[[bool, float, bytes], None] | None = None
        """Called with (outbound, now, raw frame) for every frame either way: the tlog hook."""
        self.on_note: Callable[[str], None] | None = None
        """Called with one line the first time each kind of nonsense rate report is dropped."""

    # -- sans-IO surface -----------------------------------------------------------------
    def receive_datagram(self, data: bytes, now: float, stream: bool = False) -> int:
        """Returns how many of its messages came from the vehicle (garbage and strangers: 0)."""
        self.traffic.datagram_in(len(data))
        got = 0
        for msg in self.codec.decode(data, stream=stream):
            if self.on_frame is not None:
                self.on_frame(False, now, msg.get_msgbuf())
            got += self._receive(msg, now)
        return got

    def datagrams_to_send(self, now: float) -> list[bytes]:
        self._timers(now)
        out, self._out = self._out, []
        if self.on_frame is not None:
            for buf in out:
                self.on_frame(True, now, buf)
        return out

    def lost(self, now: float) -> bool:
        period = self.cfg.heartbeat_period_s * self.cfg.lost_after_periods
        return self.mirror.sysid is not None and now - self.mirror.last_heard > period

    @property
    def _streams(self) -> tuple[tuple[int, float], ...]:
        """The streams to ask for: the config's, and with rate reports, theirs at the position's rate."""
        if not self.cfg.report_users:
            return self.cfg.streams_hz
        return (*self.cfg.streams_hz, (self.cfg.report_msg, self.cfg.position_hz or 1.0))

    @property
    def ready(self) -> bool:
        return self.phase is Phase.READY

    def send(self, msg) -> None:
        buf = self.codec.encode(msg)
        self.traffic.message_out(msg, len(buf))
        self._out.append(buf)

    def send_velocity(self, vn: float, ve: float, vd: float = 0.0) -> None:
        if not all(math.isfinite(v) for v in (vn, ve, vd)):
            raise ValueError(f"{self.name}: velocity set-point must be finite, got {(vn, ve, vd)}")
        self._setpoint(m.MAVLink_set_position_target_local_ned_message(
            0, self._sysid, AUTOPILOT, m.MAV_FRAME_LOCAL_NED, TYPEMASK_VELOCITY, 0, 0, 0, vn, ve, vd, 0, 0, 0, 0, 0))

    def send_position(self, n: float, e: float, d: float) -> None:
        self._setpoint(m.MAVLink_set_position_target_local_ned_message(
            0, self._sysid, AUTOPILOT, m.MAV_FRAME_LOCAL_NED, TYPEMASK_POSITION, n, e, d, 0, 0, 0, 0, 0, 0, 0, 0))

    def _setpoint(self, msg) -> None:
        if self.phase is Phase.TAKEN:
            self.withheld += 1
            return
        self._sp = msg
        self.send(msg)

    def resend_setpoint(self) -> bool:
        """The newest set-point once more (PX4 counts the stream, not the news); False if none.
        The driver calls it every ``setpoint_period`` of the vehicle's time."""
        if self._sp is None:
            return False
        self.send(self._sp)
        return True

    def stop_setpoints(self) -> None:
        """No more set-points (landing): the stream that PX4 needs ends here."""
        self._sp = None

    @property
    def setpoint_period(self) -> float | None:
        """How often set-points must go out (None: once per slot will do)."""
        if not self.control.stream_setpoints:
            return None
        return setpoint_period_s(self._loss_s, self.cfg.setpoint_period_s)

    @property
    def left_guided(self) -> bool:
        """Taken out of the guided mode by someone else (a pilot, another station, a failsafe)."""
        return self.phase is Phase.TAKEN

    def land_for_pack(self, now: float) -> None:
        """Land here for a new pack: no more set-points, NAV_LAND, and the LAND mode that
        follows is the twin's own, not a take."""
        self._sp = None
        self._enter(Phase.LANDING, now)
        self._land_acks, self._next_try = self.acks[m.MAV_CMD_NAV_LAND], now + self.cfg.retry_s
        self.command(m.MAV_CMD_NAV_LAND)

    def relaunch(self, now: float) -> None:
        """On the ground with a new pack: the bring-up from the streams on (the fence is kept)."""
        if self.phase is Phase.LANDING:
            self._enter(Phase.STREAMS, now)
            self._advance(now)

    def hand_back(self, now: float) -> None:
        """The operator's word that a taken vehicle is the twin's again: bring it up from where
        it is (the guided mode is then commanded, as at a first bring-up)."""
        if self.phase is Phase.TAKEN:
            self._handed = True
            self._enter(Phase.STREAMS, now)
            self._advance(now)

    @property
    def status(self) -> str:  # the phase in words
        return status_line(self)

    def command(self, cmd: int, *p: float, component: int = AUTOPILOT) -> None:
        if self.phase is Phase.TAKEN and cmd in STEERING:
            self.withheld += 1
            return
        self.sent[cmd] += 1
        self.send(command_long(self._sysid, cmd, *p, target_component=component))

    @property
    def unanswered(self) -> bool:
        """A command is still waiting for its ACK."""
        return any(n > self.acks[c] + self._given_up[c] for c, n in self.sent.items())

    def forget_unanswered(self) -> None:
        """Give up on ACKs that did not come (lost on the way): stop waiting for them."""
        for c, n in self.sent.items():
            self._given_up[c] = max(0, n - self.acks[c])

    @property
    def energy_j(self) -> float:
        """Energy since first contact, J (0 before the first battery sample)."""
        e0 = self.mirror.energy0_j
        return 0.0 if e0 is None else max(0.0, self.mirror.energy_j - e0)

    @property
    def _sysid(self) -> int:
        return self.mirror.sysid or 0

    # -- inbound -------------------------------------------------------------------------
    def _receive(self, msg, now: float) -> int:
        mir = self.mirror
        src = msg.get_srcSystem()
        if msg.get_type() == "HEARTBEAT" and msg.get_srcComponent() == 1 and mir.sysid is None:
            if self.cfg.expect_sysid in (None, src) and msg.type != m.MAV_TYPE_GCS:
                mir.sysid, mir.autopilot = src, msg.autopilot
                self.control = for_autopilot(msg.autopilot)
        if mir.sysid is None or src != mir.sysid:
            self.traffic.unknown_system += 1
            return 0
        self._handle(msg, now)
        return 1

    def _handle(self, msg, now: float) -> None:
        self.traffic.message_in(msg)
        reports = self.mirror.reports
        kinds = len(reports.bad) if reports is not None else 0
        update_mirror(self.mirror, msg, now)
        if reports is not None and len(reports.bad) > kinds and self.on_note is not None:
            self.on_note(f"{self.name}: rate report dropped: {self.mirror.report_dropped} (such chunks are counted, the rest kept)")
        kind = msg.get_type()
        if self.phase is Phase.STREAMS and kind == self._report and not self._reports_off:
            self._reports_off = True  # they come: off until the first slot turns them on (no bring-up reads them)
            self.command(m.MAV_CMD_SET_MESSAGE_INTERVAL, self.cfg.report_msg, -1, component=RATE_COMPID)
        if kind == "COMMAND_ACK":
            self._on_ack(msg, now)
        elif kind == "PARAM_VALUE" and msg.param_id == self.control.loss_param:
            self._loss_s = msg.param_value
        elif kind == "PARAM_VALUE" and msg.param_id == self.control.capacity_param:
            self.mirror.capacity_mah = msg.param_value if msg.param_value > 0 else math.nan  # PX4: -1 is unset
        elif kind == "PARAM_VALUE" and self.phase is Phase.FENCE:
            self.fence.answer(msg.param_id, msg.param_value, msg.param_type)
        msg_id = msg.msg_id if kind.startswith("UNKNOWN_") else msg.get_msgId()  # an id the dialect lacks: still a stream
        if (self.control.quiet_unasked and kind not in self._wanted and kind not in NEVER_QUIET and kind not in self._quieted
                and msg_id not in EVENTS):
            if self.phase is not Phase.HEARTBEAT:  # (PX4 takes SET_MESSAGE_INTERVAL: no fallback to spoil)
                self._quieted.add(kind)
                self.command(m.MAV_CMD_SET_MESSAGE_INTERVAL, msg_id, -1)
        self._advance(now)

    def _on_ack(self, ack, now: float) -> None:
        if ack.target_system in (0, self.cfg.gcs_sysid):
            self.acks[ack.command] += 1
        ok = ack.result == m.MAV_RESULT_ACCEPTED
        if ack.command == m.MAV_CMD_SET_MESSAGE_INTERVAL and not ok and self.phase is Phase.STREAMS and not self.control.quiet_unasked:
            self._fallback = True  # (PX4 has SET_MESSAGE_INTERVAL; its refusals are of quieting a non-stream)
        elif ack.command == m.MAV_CMD_COMPONENT_ARM_DISARM and self.phase is Phase.ARM:
            if ok:
                # ArduCopter disarms if the takeoff does not follow within seconds: send it now.
                self._enter(Phase.TAKEOFF, now)
                self._takeoff()
                self._next_try = now + self.cfg.retry_s
            else:
                self._next_try = now + self._backoff
                self._backoff = min(self._backoff * 2, self.cfg.backoff_max_s)
        elif ack.command == m.MAV_CMD_NAV_TAKEOFF and self.phase is Phase.TAKEOFF:
            if ok or (self.mirror.armed and -self.mirror.ned[2] > self.cfg.airborne_m):
                # a refusal while airborne is ArduCopter's "already flying": the first
                # takeoff's ACK was lost on the way, and the vehicle is climbing or up
                self._enter(Phase.CLIMB, now)
            else:
                self._enter(Phase.ARM, now)

    # -- the bring-up state machine --------------------------------------------------------
    def _enter(self, phase: Phase, now: float) -> None:
        self.phase = phase
        self._reports_off = self._reports_off and phase is not Phase.STREAMS
        self._phase_since = now
        self._next_try = -math.inf
        self._arm_tries = 0

    def _advance(self, now: float) -> None:
        mir = self.mirror
        ctl = self.control
        if self.phase is Phase.HEARTBEAT and mir.sysid is not None:
            self._enter(Phase.STREAMS, now)
            # first contact: the battery now, so energy is priced from here, not from boot
            self.command(m.MAV_CMD_REQUEST_MESSAGE, m.MAVLINK_MSG_ID_BATTERY_STATUS)
            for name in (ctl.loss_param, ctl.capacity_param):  # how often set-points must come; the battery's size
                if name:
                    self.send(m.MAVLink_param_request_read_message(self._sysid, AUTOPILOT, name.encode(), -1))
        if self.phase is Phase.STREAMS and all(m.mavlink_map[i].msgname in mir.seen and i in self._requested
                                               for i, _ in self._streams):
            if mir.armed and mir.mode != ctl.guided_mode and not self._handed:  # flown by someone else: not ours to take
                self._take(now)
                return
            if self.cfg.fence is not None and self.fence is None:
                self.fence = FenceSetup(fence_params(ctl, *self.cfg.fence), bytewise=ctl.bytewise)
                self._enter(Phase.FENCE, now)
            else:
                self._enter(Phase.MODE if ctl.mode_before_arm else Phase.ARM, now)
        if self.phase is Phase.FENCE and self.fence.done:
            self._enter(Phase.MODE if ctl.mode_before_arm else Phase.ARM, now)
        if self.phase is Phase.READY and mir.mode is not None and mir.mode != ctl.guided_mode:
            self._take(now)
        if self.phase is Phase.TAKEN and mir.mode == ctl.guided_mode:  # put back in the guided mode: handed back
            if mir.armed and -mir.ned[2] > self.cfg.airborne_m:
                self._enter(Phase.READY, now)
            else:  # on the ground: brought up from there, as by the operator's word
                self.hand_back(now)
                return
        if self.phase is Phase.MODE and mir.mode == ctl.guided_mode:
            self._enter(Phase.ARM if ctl.mode_before_arm else Phase.READY, now)
        if self.phase is Phase.CLIMB and not mir.armed and mir.mode is not None and now - self._phase_since > self.cfg.disarmed_after_s:
            self._enter(Phase.ARM, now)  # it disarmed on the ground: start again
        if self.phase is Phase.CLIMB and settled(mir, self.cfg.takeoff_alt_m, self.cfg):
            if ctl.mode_before_arm:
                self._enter(Phase.READY, now)
            else:  # PX4: hold here by set-point, streamed from before the switch to OFFBOARD
                self._enter(Phase.MODE, now)
                self.send_position(mir.ned[0], mir.ned[1], -self.cfg.takeoff_alt_m)

    def _take(self, now: float) -> None:
        self._enter(Phase.TAKEN, now)
        self._sp = None  # PX4's stream ends here too: nothing is sent that could fight the pilot
        self.taken_by = who_took(self.control, self.mirror, now)

    def _takeoff(self) -> None:
        self.command(m.MAV_CMD_NAV_TAKEOFF, *takeoff_params(self.control, self.cfg.takeoff_alt_m, self.mirror.home_alt_m))

    def _timers(self, now: float) -> None:
        if now >= self._next_hb:
            p = self.cfg.heartbeat_period_s  # on a grid: checks between messages do not stretch it
            self._next_hb = self._next_hb + p if now - self._next_hb < p else now + p
            self.send(m.MAVLink_heartbeat_message(m.MAV_TYPE_GCS, m.MAV_AUTOPILOT_INVALID, 0, 0, 0, m.MAV_STATE_STANDBY))
        if self.phase in (Phase.READY, Phase.FAILED, Phase.HEARTBEAT, Phase.CLIMB, Phase.TAKEN) or now < self._next_try:
            return
        if self.phase is Phase.ARM and now - self._phase_since > self.cfg.arm_timeout_s and self._arm_tries >= self.cfg.arm_tries_to_fail:
            self.phase = Phase.FAILED
            self.error = (f"{self.name}: refused to arm for {self.cfg.arm_timeout_s:.0f} s over {self._arm_tries} tries "
                          f"(last: {self.mirror.last_text!r})")
            return
        self._next_try = now + self.cfg.retry_s
        if self.phase is Phase.STREAMS:
            for msg_id, hz in self._streams:
                if m.mavlink_map[msg_id].msgname in self.mirror.seen and msg_id in self._requested:
                    continue  # asked for once even when it comes unasked (PX4): at the twin's rate
                if now - self._requested.get(msg_id, -math.inf) < max(self.cfg.retry_s, self.cfg.silent_intervals / hz):
                    continue
                self._requested[msg_id] = now
                if self.cfg.report_users and msg_id == self.cfg.report_msg:  # the payload component's, not the autopilot's
                    self.command(m.MAV_CMD_SET_MESSAGE_INTERVAL, msg_id, 1e6 / hz, component=RATE_COMPID)
                    continue
                self.command(m.MAV_CMD_SET_MESSAGE_INTERVAL, msg_id, 1e6 / hz)
                if self._fallback:
                    self.send(m.MAVLink_request_data_stream_message(self._sysid, AUTOPILOT, DATA_STREAM_GROUP.get(msg_id, 0), max(1, round(hz)), 1))
        elif self.phase is Phase.FENCE:
            for msg in self.fence.messages(self._sysid, AUTOPILOT):
                self.send(msg)
            if self.fence.error:
                self.phase, self.error = Phase.FAILED, f"{self.name}: {self.fence.error}"
        elif self.phase is Phase.MODE:
            self.command(m.MAV_CMD_DO_SET_MODE, *self.control.set_mode_params)
        elif self.phase is Phase.ARM:
            if self.control.takeoff_amsl and not math.isfinite(self.mirror.home_alt_m):
                return  # PX4's takeoff altitude is AMSL: wait for a global position with home
            self.arm_attempts += 1
            self._arm_tries += 1
            self.command(m.MAV_CMD_COMPONENT_ARM_DISARM, 1)
            self._next_try = now + max(self._backoff, self.cfg.retry_s)
        elif self.phase is Phase.TAKEOFF:
            self._takeoff()
        elif self.phase is Phase.LANDING and self.acks[m.MAV_CMD_NAV_LAND] <= self._land_acks and self.mirror.armed:
            self.command(m.MAV_CMD_NAV_LAND)  # lost on the way (a lossy link): until it is acknowledged

