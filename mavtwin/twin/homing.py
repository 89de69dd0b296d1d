"""Homing between episodes: every vehicle back over home (the hangar) at the flight height,
and the position stream re-aligned to slot ends after it (``Homing``, mixed into
``PhysicalFleet``, whose sessions, links, clock and marks it uses).

While homing the rate reports, which no slot reads there, are off, and once every vehicle is
``NEAR_SLOTS`` slots from home the position samples come ``HOMING_SAMPLES`` times a slot.
Homing ends at the first of those fast samples on which every vehicle is within
``HOME_TOL_M`` of home, slower than ``HOME_SPEED_MPS``, and settled at the height. Two things
keep that end off a knife edge. ArduCopter SITL overshoots home to 0.49–0.52 m: with a
tolerance of 0.5 m, a centimetre of overshoot moved the end from its turn to its creep back
(a whole slot at one sample a slot, about 300 J); the tolerance of 1 m ends it at the turn.
And at four samples a slot the turn is caught within a quarter slot. The way in is sampled
once a slot: at four a slot, with 256 vehicles in lockstep, homing took as long as 58
training slots.
"""

from __future__ import annotations

import math
import time

from mavtwin.link.session import LinkError, settled
from mavtwin.twin.loop_host import every
from sim_vehicles.wire.dialect import mavlink as m
from sim_vehicles.wire.rate_report import RATE_COMPID

HOMING_SAMPLES = 4
"""Position samples per slot while homing."""
NEAR_SLOTS = 2
"""Homing samples fast once every vehicle is this many slots from home; one a slot before."""
HOME_SPEED_MPS = 0.3
"""Home: below this horizontal speed (and within the tolerance, settled at the height)."""
HOME_TOL_M = 1.0
"""Home: within this of it, horizontally. Above ArduCopter's overshoot of home (0.49-0.52 m
in SITL), so homing ends where that overshoot turns (a centimetre more of it moves the end by
a centimetre's time), not where it creeps back inside a line drawn through its turn."""


def at_home(ned, vel, tol_m: float) -> bool:
    """Within ``tol_m`` of home horizontally and slower than ``HOME_SPEED_MPS``: pure."""
    return math.hypot(ned[0], ned[1]) < tol_m and math.hypot(vel[0], vel[1]) < HOME_SPEED_MPS


class Homing:
    def go_home(self, alt_m: float, tol_m: float = HOME_TOL_M, timeout_s: float = 120.0) -> None:
        """Fly every vehicle back over home (the hangar) at ``alt_m`` and wait until it holds."""
        self._call(self._go_home(alt_m, tol_m, timeout_s))

    async def _go_home(self, alt_m: float, tol_m: float, timeout_s: float) -> None:
        t0 = time.monotonic()

        def home() -> bool:
            return all(at_home(s.mirror.ned, s.mirror.vel, tol_m) and settled(s.mirror, alt_m, s.cfg) for s in self.sessions)

        if home():
            return
        for s, link in zip(self.sessions, self._links):  # on the way first: the mark's round trip is flown
            s.send_position(0.0, 0.0, -alt_m)
            link.flush()
        await self._mark("homing")
        per_slot = HOMING_SAMPLES if self._near(tol_m) else 1
        await self._position_rate(per_slot, reports=False)
        samples, ss = 0, self.sessions
        while per_slot == 1 or not home():  # the end is only ever decided on the fast samples
            self._check_alive()
            if time.monotonic() - t0 > timeout_s:
                raise LinkError("vehicles did not return home in time")
            if per_slot == 1 and self._near(tol_m):
                per_slot, samples = HOMING_SAMPLES, 0
                await self._position_rate(per_slot, reports=False)
                continue
            piece_ms = round(self.tau_s * 1000 / per_slot)
            fresh = samples % per_slot == 0
            if fresh:  # the position set-point once a slot, as before (PX4's stream resends it between)
                for s, link in zip(self.sessions, self._links):
                    s.send_position(0.0, 0.0, -alt_m)
                    link.flush()
            samples += 1
            self._stream(fresh=fresh)
            if self.lockstep:  # the stream restarted with the advance: its samples land on each piece's end
                await self._advance_slot(piece_ms)
                self._flush_all()
                end = self.clock.time_ms
                await self._until(every(len(ss), lambda i: ss[i].mirror.position_ms >= end), self.sample_grace_s)
            else:  # each vehicle's next sample
                ends = [s.mirror.position_ms + 1 for s in self.sessions]
                await self._until(every(len(ss), lambda i: ss[i].mirror.position_ms >= ends[i] or ss[i].lost(self.session_now(i))),
                                  self._free_wait_s())
        await self._begin_slots()

    def _near(self, tol_m: float) -> bool:
        """Every vehicle within ``NEAR_SLOTS`` slots of home at its speed now (at least 1 m/s):
        from here homing samples fast. A vehicle slows as it comes in, so its speed now is the
        most it flies, and a centimetre that moves this switch by a slot still leaves the end
        to the fast samples."""
        return all(math.hypot(*s.mirror.ned[:2]) < tol_m + NEAR_SLOTS * self.tau_s * max(math.hypot(*s.mirror.vel[:2]), 1.0)
                   for s in self.sessions)

    async def _position_rate(self, per_slot: int, reports: bool, position: bool = True) -> None:
        """Ask every vehicle for ``per_slot`` position samples a slot from now (the stream
        restarts, so in lockstep they land on the ends of each slot's pieces), and for its rate
        reports at one a slot, or none; ``position=False`` asks for the reports alone. Waits for
        the ACKs (lockstep vehicles answer at once)."""
        hz = self.sessions[0].cfg.position_hz * per_slot
        with_reports = bool(self.sessions[0].cfg.report_users)
        asks = int(position) + with_reports
        if not asks:
            return
        cmd = m.MAV_CMD_SET_MESSAGE_INTERVAL

        def ask(s) -> None:
            if position:
                s.command(cmd, m.MAVLINK_MSG_ID_LOCAL_POSITION_NED, 1e6 / hz)
            if with_reports:
                s.command(cmd, s.cfg.report_msg, 1e6 / s.cfg.report_hz if reports else -1, component=RATE_COMPID)

        if position:
            self._per_slot = per_slot
        await self._ask_all(ask, lambda s: s.acks[cmd], lambda s, b: s.acks[cmd] >= b + asks, self.answer_wait_s(2.0))

    def _free_wait_s(self) -> float:
        """Free-running: the longest wait for a slot's sample, in wall time (the speedup is unknown)."""
        cfg = self.sessions[0].cfg
        return self.tau_s + cfg.heartbeat_period_s * cfg.lost_after_periods + 1.0

    def align_streams(self) -> None:
        """Lockstep: restart the position stream now, so its samples land on slot ends. It waits
        for each vehicle's ACK (``answer_wait_s``): the fleet's drain-before-step
        barrier sees only datagrams already at its sockets, not ones a router or relay still holds."""
        if not self.lockstep:
            return
        self._call(self._position_rate(1, reports=True))  # the reports ride with the samples
        self.sync.realign()  # the report period counts from this restart
