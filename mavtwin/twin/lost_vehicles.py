"""Losing and finding vehicles: the fleet's checks for a silent vehicle or one that left its
guided mode, and the rejoin that brings them back (``LostVehicles``, mixed into
``PhysicalFleet``, whose sessions, links, clocks and phase marks it uses).
"""

from __future__ import annotations

import asyncio
import time
from typing import Callable

from mavtwin.link.phases import Phase
from mavtwin.link.session import LinkError, VehicleSession
from sim_vehicles.wire.signing import Signing


class VehicleLost(LinkError):
    """A physical vehicle went silent for 3 heartbeat periods, or was taken out of its guided mode."""


class LostVehicles:
    def _lost(self) -> list[bool]:
        return [s.lost(self.session_now(i)) for i, s in enumerate(self.sessions)]

    def _check_alive(self) -> None:
        lost = [s.name for s, gone in zip(self.sessions, self._lost()) if gone]
        if lost:
            raise VehicleLost(f"{', '.join(lost)} silent for {self.sessions[0].cfg.lost_after_periods:g} heartbeat periods: flagged lost")
        self._check_taken(self.sessions)

    @staticmethod
    def _check_taken(sessions) -> None:
        left = [s for s in sessions if s.left_guided]
        if left:  # a pilot, another station or a failsafe took it: it is theirs until handed back
            raise VehicleLost("; ".join(f"{s.name} was taken out of {s.control.guided_name}: now in {s.taken_by}" for s in left)
                              + ". The twin sends it nothing that steers until it is back in the guided mode (the pilot's "
                              "switch or a ground station) or handed back (mavtwin hand-back RUN_DIR)")

    def rejoin(self, timeout_s: float = 60.0, handed_back: Callable[[], bool] | None = None,
               say: Callable[[str], None] | None = None) -> None:
        """After ``VehicleLost``: wait until every vehicle is heard again and flying. One that
        came back from a restart (disarmed, or its clock went back) gets a fresh session and
        the whole bring-up; its traffic counters carry on. A taken vehicle is waited for, never
        switched back: it rejoins when it is in the guided mode again, or when ``handed_back()``
        says the operator gave it back (then it is brought up from where it is); ``say`` hears
        of each vehicle taken while it waits. ``LinkError`` on timeout."""
        self._call(self._rejoin(timeout_s, handed_back, say))

    async def _rejoin(self, timeout_s: float, handed_back=None, say=None) -> None:
        t0 = time.monotonic()
        told = {s.name for s in self.sessions if s.left_guided}
        await self._mark("bring_up", fresh=False)  # a vehicle is silent: book what is known
        while True:
            if time.monotonic() - t0 > timeout_s:
                raise VehicleLost(f"vehicles did not come back within {timeout_s:.0f} s: "
                                  + ", ".join(f"{s.name}: {s.status}" for s in self.sessions))
            if self.lockstep:
                try:
                    await self._advance(100)
                except LinkError:  # the fleet (and its clock) is still down, or a new one just answered
                    await asyncio.sleep(0.25)
                    continue
                self._flush_all()
                await self._answers()
                if self.fleet_restarted:  # a new fleet: its clock went back (``_advance``)
                    self.fleet_restarted = False
                    for i in range(len(self.sessions)):
                        self._renew(i)
            else:
                await asyncio.sleep(0.1)
            for sess in self.sessions:
                if sess.left_guided and sess.name not in told and say is not None:
                    say(f"{sess.name} was taken out of {sess.control.guided_name} too: now in {sess.taken_by}")
                told |= {sess.name} if sess.left_guided else set()
            if handed_back is not None and any(s.left_guided for s in self.sessions) and handed_back():
                for i, sess in enumerate(self.sessions):
                    sess.hand_back(self.session_now(i))
            for i, sess in enumerate(self.sessions):
                if sess.lost(self.session_now(i)) or sess.mirror.mode is None:
                    continue
                on_ground = (sess.ready or sess.phase is Phase.LANDING) and not sess.mirror.armed
                if sess.mirror.rebooted or on_ground:  # (LANDING: lost mid-swap; the next homing swaps again if due)
                    self._renew(i)  # answering, but it restarted or is on the ground: bring it up again
            if all(sess.ready for sess in self.sessions) and not any(self._lost()):
                await self._begin_slots()  # a renewed session's bring-up turned its reports off
                return

    def _renew(self, i: int) -> None:
        old = self.sessions[i]
        self._energy_before[i] += old.energy_j
        sig = old.codec.signing  # same key and clock; the stream state starts afresh with the vehicle
        new = VehicleSession(old.cfg, name=old.name, signing=Signing(sig.key, sig.clock_us) if sig else None)
        new.traffic, new.on_frame = old.traffic, old.on_frame
        self.sessions[i] = new
        self._links[i].session = new
