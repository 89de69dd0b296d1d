"""Pack swaps: landing the vehicles whose pack is low, waiting for a new one, and bringing
them up again (``PackSwaps``, mixed into ``PhysicalFleet``, whose sessions, links, clock and
phase marks it uses). The whole exchange is booked as its own cost phase, ``swap``.

A swap is a vehicle that comes back with a charged pack: the same vehicle reporting a share
that covers the need again (a hot swap, the simulator's ground crew), or one that restarted
(a reboot, or another airframe at the same URL), which gets a fresh session and the whole
bring-up. A pack that comes back too low for the need is said once and waited past.
"""

from __future__ import annotations

import asyncio
import time
from typing import Callable

from mavtwin.link.energy_estimate import pack_left_j
from mavtwin.link.phases import Phase
from mavtwin.link.session import LinkError
from mavtwin.twin.lost_vehicles import VehicleLost

FULL_PCT = 99
"""A pack at this share or above is full: if it still cannot fly an episode, no swap will."""
HOLD_SILENT_S = 30.0
"""How long a vehicle holding over home may stay silent while others swap, before it is lost."""


class SwapNeverCame(LinkError):
    """A vehicle landed for a new pack and none came within the wait: the run saves and stops."""


class PackSwaps:
    def pack_left_j(self) -> list[float]:
        """Energy left in each vehicle's pack, J, from its newest BATTERY_STATUS (NaN: unknown)."""
        return [pack_left_j(s.mirror.battery_pct, s.mirror.capacity_mah, s.mirror.voltage_v) for s in self.sessions]

    def swap_packs(self, which: list[int], need_j: list[float], timeout_s: float, say: Callable[[str], None] | None = None) -> None:
        """Land vehicles ``which`` where they are (over home), wait for each to come back with a
        pack that holds ``need_j[i]``, and bring it up again; the others hold over home. The
        twin never commands a battery reset: the pack is the ground crew's (the simulator's
        own crew swaps a landed pack after SIM_BATT_SWAP_S). ``SwapNeverCame`` after ``timeout_s``."""
        self._call(self._swap(list(which), need_j, timeout_s, say or (lambda line: None)))

    def _land(self, which: list[int], need_j: list[float], say) -> None:
        for i in which:
            s = self.sessions[i]
            say(f"{s.name}: pack at {s.mirror.battery_pct} % ({self.pack_left_j()[i] / 1000:.1f} kJ), below one episode "
                f"and the reserve ({need_j[i] / 1000:.1f} kJ): landing for a new pack")
            s.land_for_pack(self.session_now(i))
            self._links[i].flush()

    def _check_holders(self, stage: dict[int, str], silent: dict[int, float]) -> dict[int, float]:
        """One being swapped may fall silent (a crew that power-cycles it); one holding over home
        may too, on a lossy link, for a moment: waited for (no episode is under way), lost only
        when silent for HOLD_SILENT_S. One taken by a pilot is theirs, as in flight."""
        holding = [i for i in range(len(self.sessions)) if stage.get(i, "up") == "up"]
        self._check_taken([self.sessions[i] for i in holding])
        now, gone = time.monotonic(), self._lost()
        silent = {i: silent.get(i, now) for i in holding if gone[i]}
        lost = [self.sessions[i].name for i, since in silent.items() if now - since > HOLD_SILENT_S]
        if lost:
            raise VehicleLost(f"{', '.join(lost)} silent for {HOLD_SILENT_S:g} s while others swapped packs: flagged lost")
        return silent

    async def _swap(self, which: list[int], need_j: list[float], timeout_s: float, say) -> None:
        t0 = time.monotonic()
        await self._mark("swap")
        await self._position_rate(1, reports=False)  # no slot reads them until the swap's end turns them on
        stage = {i: "landing" for i in which}
        landed_pct: dict[int, int] = {}
        told_short: dict[int, int] = {}
        self._land(which, need_j, say)
        silent: dict[int, float] = {}  # holding vehicle -> when it fell silent
        while not (all(v == "up" for v in stage.values()) and all(s.ready for s in self.sessions) and not any(self._lost())):
            if time.monotonic() - t0 > timeout_s:
                waiting = [f"{self.sessions[i].name}: {v}" for i, v in stage.items() if v != "up"]
                raise SwapNeverCame(f"no new pack within {timeout_s:.0f} s ({', '.join(waiting) or 'bring-up'}); "
                                    "the run saves here: swap the packs and run again with --resume")
            failed = [s.error for s in self.sessions if s.phase is Phase.FAILED]
            if failed:
                raise LinkError("after a pack swap: " + "; ".join(failed))
            if self.lockstep:  # a slot at a time while only the crew is awaited: its wait is vehicle time
                self._stream()
                waiting = all(v == "waiting for a new pack" or (v == "up" and self.sessions[i].ready) for i, v in stage.items())
                await self._advance(round(self.tau_s * 1000) if waiting else 100)
                self._flush_all()
                await self._answers()
            else:
                await asyncio.sleep(0.1)
            silent = self._check_holders(stage, silent)
            left = self.pack_left_j()  # once a pass: each is a sum over the fleet
            for i, st in stage.items():
                s = self.sessions[i]
                if st == "landing" and not s.mirror.armed and -s.mirror.ned[2] < s.cfg.airborne_m:
                    stage[i] = "waiting for a new pack"
                    landed_pct[i] = s.mirror.battery_pct
                    say(f"{s.name}: landed at {s.mirror.battery_pct} %: waiting for a new pack")
                elif st == "waiting for a new pack" and s.mirror.rebooted:
                    self._renew(i)  # another boot: a fresh session and the whole bring-up
                    stage[i] = "up"
                    self.packs[i] += 1
                    say(f"{s.name}: came back from a restart: brought up again on pack {self.packs[i]}")
                elif st == "waiting for a new pack" and left[i] >= need_j[i]:
                    s.relaunch(self.session_now(i))
                    self._links[i].flush()
                    stage[i] = "up"
                    self.packs[i] += 1
                    say(f"{s.name}: new pack at {s.mirror.battery_pct} % ({left[i] / 1000:.1f} kJ): "
                        f"taking off on pack {self.packs[i]}")
                elif st == "waiting for a new pack" and s.mirror.battery_pct >= FULL_PCT:  # full, and still short
                    raise SwapNeverCame(f"{s.name}: a full pack holds {left[i] / 1000:.1f} kJ, below the "
                                        f"{need_j[i] / 1000:.1f} kJ that an episode and the reserve need: fit a larger pack "
                                        "or shorten the episode; the run saves here")
                elif (st == "waiting for a new pack" and s.mirror.battery_pct > landed_pct[i] + 5
                      and told_short.get(i) != s.mirror.battery_pct):  # a pack came, but not one that flies an episode
                    told_short[i] = s.mirror.battery_pct
                    say(f"{s.name}: the new pack at {s.mirror.battery_pct} % holds {left[i] / 1000:.1f} kJ, below "
                        f"the {need_j[i] / 1000:.1f} kJ needed for an episode and the reserve: waiting for another")
        await self._begin_slots()  # a relaunched vehicle's bring-up turned its reports off
