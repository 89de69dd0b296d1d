"""Homing between episodes: every vehicle back over home (the hangar) at the flight height,
and the position stream re-aligned to slot ends after it (``Homing``, mixed into
``PhysicalFleet``, whose sessions, links, clock and marks it uses).

While homing, position samples come ``HOMING_SAMPLES`` times a slot and the rate reports,
which no slot reads there, not at all. Homing ends at the first sample on which every
vehicle is within the tolerance of home, slow, and settled at the height. At one sample a
slot that rule sat on a knife edge: ArduCopter SITL passes over home at one sample and
overshoots to 0.49–0.52 m at the next, about the 0.5 m tolerance, so a centimetre moved the
end by a whole slot (and its energy by about 300 J). At four a slot, a centimetre moves it
by a quarter slot at most.
"""

from __future__ import annotations

import math
import time

from mavtwin.link.session import LinkError, settled
from sim_vehicles.wire.dialect import mavlink as m
from sim_vehicles.wire.rate_report import RATE_COMPID, RATES

HOMING_SAMPLES = 4
"""Position samples per slot while homing."""
HOME_SPEED_MPS = 0.3
"""Home: below this horizontal speed (and within the tolerance, settled at the height)."""


def at_home(ned, vel, tol_m: float) -> bool:
    """Within ``tol_m`` of home horizontally and slower than ``HOME_SPEED_MPS``: pure."""
    return math.hypot(ned[0], ned[1]) < tol_m and math.hypot(vel[0], vel[1]) < HOME_SPEED_MPS


class Homing:
    def go_home(self, alt_m: float, tol_m: float = 0.5, timeout_s: float = 120.0) -> None:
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
        await self._position_rate(HOMING_SAMPLES, reports=False)
        piece_ms = round(self.tau_s * 1000 / HOMING_SAMPLES)
        samples = 0
        while not home():
            self._check_alive()
            if time.monotonic() - t0 > timeout_s:
                raise LinkError("vehicles did not return home in time")
            fresh = samples % HOMING_SAMPLES == 0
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
                await self._until(lambda: all(s.mirror.position_ms >= end for s in self.sessions), self.sample_grace_s)
            else:  # each vehicle's next sample
                ends = [s.mirror.position_ms + 1 for s in self.sessions]
                await self._until(lambda: all(s.mirror.position_ms >= e or gone
                                              for s, e, gone in zip(self.sessions, ends, self._lost())), self._free_wait_s())
        await self._position_rate(1, reports=True)  # one a slot again, restarted here: on the next slots' ends
        self.sync.realign()
        await self._mark("slots")

    async def _position_rate(self, per_slot: int, reports: bool, timeout_s: float = 2.0) -> None:
        """Ask every vehicle for ``per_slot`` position samples a slot from now (the stream
        restarts, so in lockstep they land on the ends of each slot's pieces), and for its rate
        reports at one a slot, or none. Waits for the ACKs (lockstep vehicles answer at once)."""
        hz = self.sessions[0].cfg.position_hz * per_slot
        with_reports = bool(self.sessions[0].cfg.report_users)
        cmd = m.MAV_CMD_SET_MESSAGE_INTERVAL

        def ask(s) -> None:
            s.command(cmd, m.MAVLINK_MSG_ID_LOCAL_POSITION_NED, 1e6 / hz)
            if with_reports:
                s.command(cmd, RATES, 1e6 / self.sessions[0].cfg.position_hz if reports else -1, component=RATE_COMPID)

        await self._ask_all(ask, lambda s: s.acks[cmd], lambda s, b: s.acks[cmd] >= b + 1 + with_reports, timeout_s)

    def _free_wait_s(self) -> float:
        """Free-running: the longest wait for a slot's sample, in wall time (the speedup is unknown)."""
        cfg = self.sessions[0].cfg
        return self.tau_s + cfg.heartbeat_period_s * cfg.lost_after_periods + 1.0

    def align_streams(self, timeout_s: float = 2.0) -> None:
        """Lockstep: restart the position stream now, so its samples land on slot ends. It waits
        for each vehicle's ACK (lockstep vehicles answer at once): the fleet's drain-before-step
        barrier sees only datagrams already at its sockets, not ones a router or relay still holds."""
        if not self.lockstep:
            return
        hz = self.sessions[0].cfg.position_hz
        cmd = m.MAV_CMD_SET_MESSAGE_INTERVAL

        reports = bool(self.sessions[0].cfg.report_users)

        def ask(s) -> None:
            s.command(cmd, m.MAVLINK_MSG_ID_LOCAL_POSITION_NED, 1e6 / hz)
            if reports:  # the rate reports ride with the position samples: restarted with them
                s.command(cmd, RATES, 1e6 / hz, component=RATE_COMPID)

        self._call(self._ask_all(ask, lambda s: s.acks[cmd], lambda s, b: s.acks[cmd] >= b + 1 + reports, timeout_s))
