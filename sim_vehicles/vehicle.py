"""A simulated vehicle as a sans-IO MAVLink endpoint: ``receive(msg, now_us)``, ``tick(now_us)``.

Nothing here touches a socket or a clock. Time is an argument (integer µs since boot), so
the same inputs always give the same outputs: that is what makes lockstep deterministic.
Physics advances event to event (telemetry due, a timer of the autopilot), in 0.1 s
substeps only while the control law depends on position.
"""

from __future__ import annotations

import math
from collections import Counter

from . import battery as bat
from . import battery_failsafe, commands, estimate_noise, rate_payload, response, services, telemetry, unasked
from . import kinematics as kin
from .authority import may_control, needs_control
from .autopilot import ACCEPTED, SUBSTEP_US, Autopilot
from .geo import Home
from .ground_crew import GroundCrew
from .modes import ARDUPILOT, Flavour
from .params import ParamTable
from .rc_switch import ModeSwitch
from .services import DISPATCH
from .streams import StreamSchedule, link_template
from .wire import rate_report, upstream_ids
from .wire.dialect import mavlink as m
from .wire.rate_component import RateComponent
from .wire.rate_report import RATES

COMPID = m.MAV_COMP_ID_AUTOPILOT1
HEARTBEAT_US = 1_000_000
DEFAULT_LINK = "default"
"""The link of an in-process caller that never names one (the server names each peer)."""
kin_ground_m = 0.05
"""A landed vehicle this close to the ground is on it (the shaped descent eases in, not out)."""


class Vehicle:
    def __init__(
        self,
        sysid: int,
        *,
        flavour: Flavour = ARDUPILOT,
        home: Home = Home(),
        seed: int | str = 0,
        params: dict[str, float] | None = None,
        epoch_unix_us: int = 0,
        allow: frozenset[int] | None = None,
        world=None,
    ) -> None:
        self.crew = GroundCrew()  # swaps a flown pack after SIM_BATT_SWAP_S on the ground
        if not 1 <= sysid <= 255:
            raise ValueError(f"system id must be in [1, 255], got {sysid}")
        self.sysid = sysid
        self.home = home
        self.epoch_unix_us = epoch_unix_us
        self.allow = allow  # system ids that may fly it; None: the one that armed it
        self.owner: int | None = None
        self.world = world
        """The radio world this vehicle measures (``sim_vehicles.world.World``), or None: then
        it has no payload component and reports no rates."""
        self.params = ParamTable({"SYSID_THISMAV": sysid, **(params or {})}, flavour.name)
        self._physics_cache: tuple = (-1, None)
        self.autopilot = Autopilot(flavour, self.params)
        self.state = kin.State()
        self.battery = bat.BatteryState()
        self.power_w = 0.0
        self.yaw = 0.0
        self._seed = f"{seed}:{sysid}"
        self.noise = estimate_noise.EstimateNoise(self._seed)
        """The estimate's error process: stepped by vehicle time, so no link's questions change
        what another link is told."""
        self._template = link_template(flavour, self.params, HEARTBEAT_US)
        """The streams a new link starts with (PX4's unasked ones; ArduPilot's heartbeat), on the
        phase they have had since boot; never popped itself."""
        self.unasked = unasked.schedule_for(flavour, self.params)
        self.rates = RateComponent()
        """The payload component's protocol state (with a world)."""
        self.mode_switch = ModeSwitch()  # the pilot's flight-mode switch (RC_CHANNELS_OVERRIDE on FLTMODE_CH)
        self.battery_watch = battery_failsafe.BatteryWatch()  # the battery failsafe's level and voltage timers
        self._event_seq = 0
        self._lifted = True
        """Airborne once since arming (ArduCopter's in-flight yaw alignment is said then)."""
        self.flown_us = 0
        """Vehicle time in the air, all flights (ArduCopter's STAT_FLTTIME)."""
        self.now_us = 0
        self.ignored: Counter = Counter()
        """Well-formed frames not for us (foreign target) or not understood, by reason."""
        self._out: list[tuple[m.MAVLink_message, object]] = []
        """(message, link): a link's own, or None for every link."""
        self._deferred: list[tuple[m.MAVLink_message, object]] = []
        self._text_id = 0
        self.links: dict[object, StreamSchedule] = {}
        """Each link's own stream rates, as ArduPilot keeps SRx_* and message intervals per
        channel: a stream asked for on one link is sent on that link only."""
        self._link: object = None
        """The link the frame being handled came in on (replies go there); None outside."""
        self.open_link(DEFAULT_LINK)

    # -- links -----------------------------------------------------------------------------
    def open_link(self, link) -> None:
        """A new ground-station link: the default streams, on their phase since boot."""
        if link not in self.links:
            self.links[link] = self._template.clone_at(self.now_us)

    def close_link(self, link) -> None:
        self.links.pop(link, None)

    @property
    def streams(self) -> StreamSchedule:
        """The stream schedule of the link being handled (the default link's outside a handler)."""
        return self.links[self._link if self._link is not None else DEFAULT_LINK]

    # -- the sans-IO surface --------------------------------------------------------------
    def receive(self, msg: m.MAVLink_message, now_us: int, link=DEFAULT_LINK) -> None:
        """One frame from a ground station on ``link`` (any hashable: the server uses the
        peer's address); its replies and the streams it sets are that link's."""
        self.open_link(link)
        self._advance(now_us)
        self._link = link
        try:
            self._handle(msg, now_us)
        finally:
            self._link = None

    def _handle(self, msg: m.MAVLink_message, now_us: int) -> None:
        if msg.get_msgId() == m.MAVLINK_MSG_ID_HEARTBEAT and msg.type == m.MAV_TYPE_GCS:
            self.autopilot.heard_gcs(now_us)
        handler = DISPATCH.get(msg.get_msgId())
        if handler is None:
            self.ignored[f"unhandled:{msg.get_type()}"] += 1
            return
        tgt = getattr(msg, "target_system", 0)
        comp = getattr(msg, "target_component", 0)
        if comp == rate_report.RATE_COMPID and tgt == self.sysid and self.world is not None:
            rate_payload.command(self, self.rates, msg)
            return
        if tgt not in (0, self.sysid) or comp not in (0, COMPID):
            self.ignored["foreign_target"] += 1
            return
        if not self.autopilot.armed:
            self.owner = None
        src = msg.get_srcSystem()
        if needs_control(msg) and not may_control(src, self.owner, self.allow):
            self.ignored["not_in_control"] += 1
            who = f"armed by system {self.owner}" if self.allow is None else "not on the allow-list"
            if hasattr(msg, "command") or msg.get_msgId() == m.MAVLINK_MSG_ID_SET_MODE:
                self.ack(msg, getattr(msg, "command", m.MAVLINK_MSG_ID_SET_MODE), m.MAV_RESULT_DENIED,
                         f"Denied: system {src} does not control this vehicle ({who})")
            return
        was_armed, mode = self.autopilot.armed, self.autopilot.mode
        handler(self, msg)
        self._mode_heartbeat(mode)
        if self.autopilot.armed and not was_armed:
            self.owner = src
            self.unasked.fire(unasked.ARM, now_us)
            self._lifted = False

    def tick(self, now_us: int) -> list[m.MAVLink_message]:
        """Every message due by ``now_us``, whichever link it is for."""
        return [msg for msg, _ in self.tick_links(now_us)]

    def tick_links(self, now_us: int) -> list[tuple[m.MAVLink_message, object]]:
        """(message, link) due by ``now_us``; link None: every link."""
        self._advance(now_us)
        out, self._out = self._out + self._deferred, []
        self._deferred = []
        return out

    def _streams_next_us(self) -> float:
        return min((s.next_due_us() for s in self.links.values()), default=float("inf"))

    def next_event_us(self) -> float:
        """When ``tick`` next has something to say, absent new input."""
        return min(self._streams_next_us(), self._flight_event_us(), self.unasked.next_us())

    def _flight_event_us(self) -> float:
        return min(self.autopilot.next_event_us(self.now_us), self.mode_switch.next_event_us(),
                   battery_failsafe.next_us(self.battery_watch, self.params, self.autopilot.px4, self.now_us),
                   self.crew.next_us(self.params["SIM_BATT_SWAP_S"]))

    # -- time ------------------------------------------------------------------------------
    def _advance(self, now_us: int) -> None:
        """Fly to ``now_us``, saying what falls due on the way. The flight's integration
        breaks only where the flight changes (the caller's times, the autopilot's events, the
        substeps of a position law), never where a message falls due: what is due in between
        is said from a preview of the flight. So a ground station that asks for more
        telemetry on its own link changes nothing another link is told, to the byte."""
        while True:
            self._emit_due()
            if self.now_us >= now_us:
                return
            t_next = min(now_us, self._flight_event_us())
            v_target, substeps = self.autopilot.target(self.now_us, self.state)
            if substeps:
                t_next = min(t_next, self.now_us + SUBSTEP_US)
            t_next = int(t_next)
            while (t_emit := min(self._streams_next_us(), self.unasked.next_us())) < t_next:
                self._preview(int(t_emit), v_target)
            self._integrate(t_next - self.now_us, v_target)
            self.now_us = t_next
            mode = self.autopilot.mode
            for text in self.autopilot.update(self.now_us, self.state):  # a failsafe or a breach is a warning, as both say it
                warn = any(w in text for w in ("Failsafe", "Fence Breach", "Geofence"))
                self.statustext(text, m.MAV_SEVERITY_WARNING if warn else m.MAV_SEVERITY_INFO)
            self._read_mode_switch()
            self._watch_battery()
            if self.crew.watch(self.params["SIM_BATT_SWAP_S"], self.autopilot.armed, not self.autopilot.landed, self.now_us):
                self.swap_pack()
                self.statustext("Ground crew: new pack fitted", m.MAV_SEVERITY_INFO)
            self._mode_heartbeat(mode)
            s = self.state
            if (self.autopilot.landed and self.autopilot.takeoff_alt is None and s.vz >= 0.0 and s.z != 0.0
                    and s.z > -kin_ground_m):  # touched down (not taking off): on the ground, at rest
                self.state = kin.State(s.x, s.y, 0.0)
            if not self._lifted and not self.autopilot.landed:
                self._lifted = True
                self.unasked.fire(unasked.AIRBORNE, self.now_us)
                if self.autopilot.px4:  # PX4's land detector says so (ArduCopter says nothing)
                    self.statustext("Takeoff detected\t", m.MAV_SEVERITY_INFO)

    def _watch_battery(self) -> None:
        battery_failsafe.watch(self)

    def swap_pack(self, share: float = 1.0) -> None:
        """A new pack (MAV_CMD_BATTERY_RESET on the ground): charge and failsafe levels afresh."""
        self.battery = bat.fresh_pack(self.battery_params, self.battery, share)
        self.battery_watch.reset()

    def _read_mode_switch(self) -> None:
        """The pilot moved the flight-mode switch: the mode of that position, as ArduCopter's."""
        pos = self.mode_switch.due(self.now_us)
        if pos is None:
            return
        result, _ = self.autopilot.set_mode(int(self.params[f"FLTMODE{pos}"]), self.state, self.now_us)
        if result != ACCEPTED:
            self.statustext("Flight mode change failed", m.MAV_SEVERITY_WARNING)

    def _emit_due(self) -> None:
        for link, schedule in self.links.items():
            for msg_id in schedule.pop_due(self.now_us):
                self._queue(msg_id, link)
        for what in self.unasked.due(self.now_us):
            self._unasked(what)

    def _preview(self, t_us: int, v_target: tuple[float, float, float]) -> None:
        """Say what is due at ``t_us`` from the flight integrated there in one piece from the
        last breakpoint, then put the flight back where it was."""
        kept = self.now_us, self.state, self.battery, self.power_w, self.yaw, self.flown_us
        self._integrate(t_us - self.now_us, v_target)
        self.now_us = t_us
        try:
            self._emit_due()
        finally:
            self.now_us, self.state, self.battery, self.power_w, self.yaw, self.flown_us = kept

    def _integrate(self, dt_us: int, v_target: tuple[float, float, float]) -> None:
        dt = dt_us / 1e6
        if not self.autopilot.landed:
            self.flown_us += dt_us
        speed_max, limits, bp = self._physics()
        if not self.autopilot.armed and v_target == (0.0, 0.0, 0.0) and kin.at_rest(self.state):
            # a vehicle parked and disarmed (most of a hosted fleet, most of the time): only the avionics draw
            self.power_w = bp.idle_w
            if bp.idle_w:
                self.battery = bat.drain(bp, self.battery, bp.idle_w, dt)
            return
        vx, vy = kin.clip_xy(v_target[0], v_target[1], speed_max)
        before = self.state
        self.state = s = kin.step(before, (vx, vy, v_target[2]), limits, dt)
        speed = kin.speed_xy(s)
        if speed > 0.5:
            self.yaw = math.atan2(s.vy, s.vx)
        mid_speed = 0.5 * (kin.speed_xy(before) + speed)
        lifting = self.autopilot.armed and not (self.autopilot.landed and s.z >= 0.0 and before.z >= 0.0)
        window = self.autopilot.spool_window_us()
        if lifting or window is None:  # (armed on the ground, no takeoff: idle, as SITL's 0 A)
            self.power_w = bat.power_w(bp, lifting, mid_speed, -0.5 * (before.vz + s.vz), (before.vz - s.vz) / dt if dt > 0 else 0.0)
        else:  # a takeoff's spool-up: idle, then a ramp to hover power before the climb
            share = bat.spool_share(self.now_us, self.now_us + dt_us, *window)
            # the pack drains by the step's mean; the current sensor reads the power at its end
            self.battery = bat.drain(bp, self.battery, bp.idle_w + (bp.hover_w - bp.idle_w) * share, dt)
            self.power_w = bp.idle_w + (bp.hover_w - bp.idle_w) * bat.spool_share_at(self.now_us + dt_us, *window)
            return
        self.battery = bat.drain(bp, self.battery, self.power_w, dt)

    def _physics(self) -> tuple[float, response.Response, bat.BatteryParams]:
        """The airframe's limits and battery, rebuilt only when a parameter changed: this is
        read at every event, and 500 vehicles in real time have ~40 µs per event in all."""
        p = self.params
        if self._physics_cache[0] != p.version:
            bp = bat.BatteryParams(capacity_mah=p["BATT_CAPACITY"], cells=int(p["SIM_BATT_CELLS"]), hover_w=p["SIM_HOVER_W"],
                                   drag_w_per_ms2=p["SIM_DRAG_W"], climb_w_per_ms=p["SIM_CLIMB_W"], idle_w=p["SIM_IDLE_W"],
                                   accel_w_per_ms2=p["SIM_ACCEL_W"])
            self._physics_cache = (p.version, (p["SIM_SPEED_MAX"], response.for_flavour(p, self.autopilot.px4), bp))
        return self._physics_cache[1]

    @property
    def battery_params(self) -> bat.BatteryParams:
        return self._physics()[2]

    # -- what the estimate adds (estimate_noise.py) ----------------------------------------
    def gps_noise(self, sigma: float) -> tuple[float, float]:
        return estimate_noise.gps_error(self._seed, self.now_us, sigma)

    def velocity_noise(self) -> tuple[float, float, float]:
        n = self.noise.at(self.now_us, self.params["SIM_VEL_NOISE"])
        return n[0], n[1], n[2]

    def heading_noise(self) -> float:
        return self.noise.at(self.now_us, self.params["SIM_VEL_NOISE"])[3]

    def _unasked(self, what) -> None:
        """One thing the autopilot says unasked (``unasked.py``): a periodic one by name, or an Event."""
        if isinstance(what, str):
            self._periodic(what)
        elif what.kind == "text":
            self.statustext(what.arg, m.MAV_SEVERITY_INFO)
        elif what.kind == "field":
            self.statustext(f"Field Elevation Set: {self.home.alt_m:.0f}m", m.MAV_SEVERITY_INFO)
        elif what.kind == "home":
            self._queue(m.MAVLINK_MSG_ID_GPS_GLOBAL_ORIGIN)
            self._queue(m.MAVLINK_MSG_ID_HOME_POSITION)
        elif what.kind == "param":
            if what.arg.endswith("_GND_PRESS"):
                self.params.report(what.arg, round(101325.0 * (1 - 2.25577e-5 * self.home.alt_m) ** 5.25588, 1))
            services.send_param(self, what.arg)
        elif what.kind == "events":
            for _ in range(int(what.arg)):
                self._event_seq = (self._event_seq + 1) % 65536
                self._out.append((upstream_ids.event(self._event_seq, self.now_us // 1000, 0x1000 + self._event_seq, b"\x01\x02\x03\x04\x05"), None))

    def _periodic(self, what: str) -> None:
        if what == "timesync":
            self._queue(m.MAVLINK_MSG_ID_TIMESYNC)
        elif what == "event_sequence":
            self._out.append((upstream_ids.current_event_sequence(self._event_seq), None))
        elif what == "mission_current":
            self._out.append((m.MAVLink_mission_current_message(0, 65535, 0, 0), None))  # no mission: the 4-byte payload PX4 sends
        elif what == "stats":
            self.params.report("STAT_RUNTIME", self.now_us // 1_000_000)
            services.send_param(self, "STAT_RUNTIME")
            if self._flown_s() > 0:
                self.params.report("STAT_FLTTIME", self._flown_s())
                services.send_param(self, "STAT_FLTTIME")

    def _flown_s(self) -> int:
        return int(self.flown_us // 1_000_000)

    # -- output ----------------------------------------------------------------------------
    def _mode_heartbeat(self, before) -> None:
        """ArduCopter sends a HEARTBEAT on every mode change (``Copter::set_mode``), besides its
        1 Hz one: a ground station that waits to see the mode hears it at once."""
        if self.autopilot.mode is not before and not self.autopilot.px4:
            self._queue(m.MAVLINK_MSG_ID_HEARTBEAT)

    def _queue(self, msg_id: int, link=None) -> bool:
        """Build ``msg_id`` now for ``link`` (None: every link)."""
        if msg_id == RATES:
            out = rate_payload.report(self)
            self._out.extend((msg, link) for msg in out)
            return bool(out)
        msg = telemetry.BUILDERS[msg_id](self)
        if msg is not None:
            self._out.append((msg, link))
        return msg is not None

    def emit_now(self, msg_id: int) -> int:
        """One message on request, sent after the ACK as ArduPilot does; FAILED if it has
        no valid content yet (HOME_POSITION before the position estimate)."""
        msg = telemetry.BUILDERS[msg_id](self)
        if msg is None:
            return commands.FAILED
        self._deferred.append((msg, self._link))
        return ACCEPTED

    def send(self, msg: m.MAVLink_message, to_all: bool = False) -> None:
        """A reply, on the link the frame being handled came in on (ArduPilot answers on the
        channel that asked); outside a handler, or ``to_all``, on every link."""
        self._out.append((msg, None if to_all else self._link))

    def statustext(self, text: str, severity: int) -> None:
        raw = text.encode()
        if len(raw) <= 50:  # said on every link, as both autopilots' text goes to every channel
            self.send(m.MAVLink_statustext_message(severity, raw), to_all=True)
            return
        # longer: in 50-byte chunks under one id, as the MAVLink spec (and PX4) sends them
        self._text_id = self._text_id % 65535 + 1
        for seq, i in enumerate(range(0, len(raw), 50)):
            self.send(m.MAVLink_statustext_message(severity, raw[i:i + 50], self._text_id, seq), to_all=True)

    def ack(self, msg, command: int, result: int, text: str | None = None) -> None:
        self.send(
            m.MAVLink_command_ack_message(command, result, 0, 0, msg.get_srcSystem(), msg.get_srcComponent())
        )
        for line in text.split("\n") if text else ():  # (PX4 says a failed check and the refusal in two texts)
            self.statustext(line, m.MAV_SEVERITY_INFO if result == ACCEPTED else m.MAV_SEVERITY_CRITICAL)

