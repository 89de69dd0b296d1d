"""Losing and finding vehicles: the fleet's checks for a silent vehicle or one that left its
guided mode, and the rejoin that brings them back (``LostVehicles``, mixed into
``PhysicalFleet``, whose sessions, links, clocks and phase marks it uses).
"""

from __future__ import annotations

import asyncio
import time

from mavtwin.link.session import LinkError, VehicleSession
from sim_vehicles.wire.signing import Signing


class VehicleLost(LinkError):
    """A physical vehicle went silent for 3 heartbeat periods, or left its guided mode."""


class LostVehicles:
    def _lost(self) -> list[bool]:
        return [s.lost(self.session_now(i)) for i, s in enumerate(self.sessions)]

    def _check_alive(self) -> None:
        lost = [s.name for s, gone in zip(self.sessions, self._lost()) if gone]
        if lost:
            raise VehicleLost(f"{', '.join(lost)} silent for {self.sessions[0].cfg.lost_after_periods:g} heartbeat periods: flagged lost")
        left = [s for s in self.sessions if s.left_guided]
        if left:  # a failsafe or another station took it: its set-points are no longer flown
            raise VehicleLost("; ".join(f"{s.name} left {s.control.guided_name} (now custom mode {s.mirror.mode}, "
                                        f"last text {s.mirror.last_text!r})" for s in left))

    def rejoin(self, timeout_s: float = 60.0) -> None:
        """After ``VehicleLost``: wait until every vehicle is heard again and flying. One that
        came back from a restart (disarmed, or its clock went back) gets a fresh session and
        the whole bring-up; its traffic counters carry on. ``LinkError`` on timeout."""
        self._call(self._rejoin(timeout_s))

    async def _rejoin(self, timeout_s: float) -> None:
        t0 = time.monotonic()
        await self._mark("bring_up", fresh=False)  # a vehicle is silent: book what is known
        last_ms = self.clock.time_ms if self.lockstep else None
        while True:
            if time.monotonic() - t0 > timeout_s:
                raise VehicleLost(f"vehicles did not come back within {timeout_s:.0f} s: "
                                  + ", ".join(f"{s.name}: {s.status}" for s in self.sessions))
            if self.lockstep:
                try:
                    await self._advance(100)
                except LinkError:  # the fleet (and its clock) is still down
                    await asyncio.sleep(0.25)
                    continue
                self._flush_all()
                await self._answers()
                if last_ms is not None and self.clock.time_ms < last_ms:  # a new fleet: time began again
                    for i in range(len(self.sessions)):
                        self._renew(i)
                last_ms = self.clock.time_ms
            else:
                await asyncio.sleep(0.1)
            for i, sess in enumerate(self.sessions):
                if sess.ready and sess.mirror.mode is not None and (not sess.mirror.armed or sess.left_guided) \
                        and not sess.lost(self.session_now(i)):
                    self._renew(i)  # answering, but on the ground (it restarted) or out of guided: bring it up again
            if all(sess.ready for sess in self.sessions) and not any(self._lost()):
                self.sync.realign()
                await self._mark("slots")
                return

    def _renew(self, i: int) -> None:
        old = self.sessions[i]
        self._energy_before[i] += old.energy_j
        sig = old.codec.signing  # same key and clock; the stream state starts afresh with the vehicle
        new = VehicleSession(old.cfg, name=old.name, signing=Signing(sig.key, sig.clock_us) if sig else None)
        new.traffic, new.on_frame = old.traffic, old.on_frame
        self.sessions[i] = new
        self._links[i].session = new
