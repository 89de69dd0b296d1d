"""The physical part of the fleet: K MAVLink vehicles behind sessions, driven slot by slot.

A synchronous facade over the asyncio link; ``LoopHost`` says where its loop runs.
Slot timing follows the vehicles' own clocks: in lockstep the twin advances the fleet's
clock and waits for each vehicle's sample stamped at the slot's end; free-running, slot ends
lie on a tau grid of each vehicle's time_boot_ms (``SlotSync``), homing moves by the same
samples, and each session's timers run on its vehicle's clock (``VehicleClock``), so a flight
costs the same at any SITL speedup. A sample that does not come (a lossy link) leaves that
vehicle's mirror stale for the slot, and counted; a vehicle silent for 3 heartbeat periods
is lost. Costs are booked per phase (``CostLedger``) at each boundary, on a battery sample
asked for there.
"""

from __future__ import annotations

import asyncio
import sys
import time
from pathlib import Path

from mavtwin.errors import ConfigError
from mavtwin.link.lockstep import LockstepClock
from mavtwin.link.session import LinkError, Phase, SessionConfig, VehicleSession
from mavtwin.link.udp import Link, open_link
from mavtwin.link.vehicle_clock import VehicleClock
from mavtwin.twin.cost_phases import CostLedger
from mavtwin.twin.fence import guard
from mavtwin.twin.homing import Homing
from mavtwin.twin.loop_host import LoopHost, every
from mavtwin.twin.lost_vehicles import LostVehicles, VehicleLost
from mavtwin.twin.pack_swaps import PackSwaps
from mavtwin.twin.setpoint_stream import SetpointStream
from mavtwin.twin.slot_sync import SlotSync
from sim_vehicles.wire.datagram import CallbackDatagrams
from sim_vehicles.wire.dialect import mavlink as m
from sim_vehicles.wire.signing import Signing
from sim_vehicles.wire.spin_wait import default_spin_us
from sim_vehicles.wire.tlog_write import TlogWriter
from sim_vehicles.wire.urls import parse


def _check_urls(urls: list[str], clock_url: str | None) -> None:
    if not urls:
        raise ConfigError("a physical fleet needs at least one vehicle URL")
    for u in urls:
        parse(u)
    if clock_url:
        parse(clock_url, ("udpout",), "clock URL")


class PhysicalFleet(LostVehicles, PackSwaps, Homing):
    def __init__(
        self,
        urls: list[str],
        clock_url: str | None = None,
        cfg: SessionConfig = SessionConfig(),
        tau_s: float = 1.0,
        slot_timeout_s: float = 3.0,
        log_dir: str | Path | None = None,
        log_prefix: str = "vehicle",
        signing_key: bytes | None = None,
        spin_us: int | None = None,
    ) -> None:
        """``log_dir``: record each vehicle link, both ways, as ``log_dir/<log_prefix>-NN.tlog``
        (NN = 1-based position in ``urls``). Timestamps are the wall clock at start plus the
        session clock, so a lockstep log carries vehicle time. ``signing_key``: sign every
        frame (vehicles and lockstep clock) and accept only frames signed with it.
        ``spin_us``: in lockstep, how long the loop polls before it sleeps (None:
        ``MAVTWIN_SPIN_US``, else 1000; 0: off)."""
        _check_urls(urls, clock_url)
        if cfg.position_hz is None:
            raise ConfigError("a physical fleet mirrors LOCAL_POSITION_NED: SessionConfig.streams_hz must ask for it")
        self.urls = list(urls)
        self.tau_s = tau_s
        self.fleet_restarted = False
        """Lockstep: the clock went back (a relaunched fleet answered); ``rejoin`` renews every session."""
        self._per_slot = 1
        """Position samples a slot as last asked (bring-up asks one; homing more near home)."""
        self.fence_guarded = 0
        """Velocity set-points scaled down so that the slot ends inside the vehicle's fence."""
        self.slot_timeout_s = slot_timeout_s
        self.sample_grace_s = 0.05
        """How long past a slot's end (wall time) to wait for its position sample."""
        self.sync = SlotSync(len(urls), round(tau_s * 1000), sample_ms=round(1000 / cfg.position_hz), reports=bool(cfg.report_users),
                             report_every=cfg.report_every)
        self.lockstep = clock_url is not None
        self._epoch_us = int(time.time() * 1e6)  # the session clock starts at 0 in lockstep
        if not self.lockstep:
            self._epoch_us -= int(time.monotonic() * 1e6)
        self.clock = LockstepClock(signing=self._signing(signing_key)) if self.lockstep else None
        self.sessions = [VehicleSession(cfg, name=f"vehicle at {u}", signing=self._signing(signing_key)) for u in urls]
        for s in self.sessions:
            s.on_note = lambda text: print(f"mavtwin: {text}", file=sys.stderr, flush=True)
        self.clocks = [None if self.lockstep else VehicleClock(time.monotonic()) for _ in urls]
        self.ledger = CostLedger(len(urls))
        self.stream = SetpointStream(len(urls))
        self.packs = [1] * len(urls)
        """Packs each vehicle has flown on, the first included (``PackSwaps``)."""
        self._energy_before = [0.0] * len(urls)
        """Energy that earlier sessions of each vehicle measured (before a restart)."""
        self.logs: list[TlogWriter] = self._open_logs(log_dir, log_prefix) if log_dir is not None else []
        self._host = LoopHost(threaded=not self.lockstep, spin_us=default_spin_us() if spin_us is None else spin_us)
        self._loop, self._call, self._poke, self._until = self._host.loop, self._host.call, self._host.poke, self._host.until
        self._links: list[Link] = []
        self._clock_send = None
        self._closed = False
        self._connect(clock_url)

    def _signing(self, key: bytes | None) -> Signing | None:
        """One signer per link, stamped in the fleet's clock."""
        return Signing(key, lambda: self._epoch_us + int(self.now() * 1e6)) if key else None

    def _open_logs(self, log_dir: str | Path, prefix: str) -> list[TlogWriter]:
        logs = []
        for k, s in enumerate(self.sessions, 1):
            w = TlogWriter(Path(log_dir) / f"{prefix}-{k:02d}.tlog")
            s.on_frame = lambda out, now, buf, w=w: w.write(self._epoch_us + int(self.now() * 1e6), buf)
            logs.append(w)
        return logs

    def _connect(self, clock_url: str | None) -> None:
        try:
            self._call(self._open(clock_url), timeout=10)
        except OSError as exc:  # a udpin port already taken, a tcp peer not listening
            self.close(land=False)
            raise LinkError(f"cannot open the links to {', '.join(self.urls)}: {exc.strerror or exc}") from None
        except BaseException:
            self.close(land=False)
            raise

    # -- plumbing --------------------------------------------------------------------------
    def now(self) -> float:
        """The fleet's clock: lockstep time in s, or the wall clock (logs and signing use it)."""
        if self.lockstep:
            return (self.clock.time_ms or 0) / 1000.0
        return time.monotonic()

    def session_now(self, i: int) -> float:
        """The clock vehicle i's session runs on: lockstep time, or that vehicle's own."""
        return self.now() if self.lockstep else self.clocks[i].now(time.monotonic())

    def _heard(self, i: int) -> None:
        if not self.lockstep:
            self.clocks[i].heard(time.monotonic(), self.sessions[i].mirror.time_boot_ms)
        self._poke()

    async def _open(self, clock_url: str | None) -> None:
        for i, (s, u) in enumerate(zip(self.sessions, self.urls)):
            self._links.append(await open_link(u, s, lambda i=i: self.session_now(i), lambda i=i: self._heard(i)))
        if clock_url:
            cu = parse(clock_url)

            def on_clock(data: bytes, addr) -> None:
                if self.clock.receive_datagram(data):
                    self._poke()

            transport, _ = await self._loop.create_datagram_endpoint(lambda: CallbackDatagrams(on_clock), remote_addr=(cu.host, cu.port))
            self._clock_send = transport.sendto
            self._clock_transport = transport
        self._ticker = self._loop.create_task(self._tick())
        if not self.lockstep:
            self._streamer = self._loop.create_task(self._stream_free())

    async def _tick(self) -> None:
        while True:  # heartbeats and retries of every session
            for link in self._links:
                link.flush()
            self._poke()  # conditions on time (a vehicle going silent) are checked here
            await asyncio.sleep(0.05)

    async def _advance(self, dt_ms: float) -> None:
        n, before = self.clock.acks, self.clock.time_ms
        self._clock_send(self.clock.advance_request(dt_ms))
        if not await self._until(lambda: self.clock.acks > n, self.slot_timeout_s):
            raise LinkError("the lockstep clock did not answer: is the fleet running with --lockstep?")
        if before is not None and self.clock.time_ms is not None and self.clock.time_ms < before:
            # a relaunched fleet answered: its vehicles are new, whatever their heartbeats say
            # (one in its boot mode must not read as taken by a pilot), so rejoin renews them all
            self.fleet_restarted = True
            raise VehicleLost(f"the lockstep clock went back from {before} to {self.clock.time_ms} ms: the fleet restarted")

    # -- the set-point stream (PX4 leaves OFFBOARD when it stops) -------------------------------
    def _stream(self, fresh: bool = False) -> None:
        """Resend each set-point due in its vehicle's time (``SetpointStream``)."""
        periods = [s.setpoint_period for s in self.sessions]
        if not any(periods):  # ArduPilot only: one set-point per slot
            return
        wall = time.monotonic()
        times = [self.now() if self.lockstep else c.lead(wall) for c in self.clocks]
        for i in self.stream.due(periods, times, fresh):
            if self.sessions[i].resend_setpoint():
                self.stream.resent(i, times[i])
                self._links[i].flush()

    async def _stream_free(self) -> None:
        while True:
            self._stream()
            await asyncio.sleep(SetpointStream.wall_wait([s.setpoint_period for s in self.sessions], [c.rate for c in self.clocks]))

    async def _advance_slot(self, ms: int) -> None:
        """Lockstep: advance ``ms`` in pieces no longer than the shortest set-point period, the
        set-points resent between them."""
        periods = [s.setpoint_period for s in self.sessions if s.setpoint_period]
        piece = max(1, int(min(periods) * 1000)) if periods else ms
        done = 0
        while done < ms:
            if done:
                self._stream()
                self._flush_all()
            d = min(piece, ms - done)
            await self._advance(d)
            done += d

    def _flush_all(self) -> None:
        for link in self._links:
            link.flush()

    # -- bring-up and homing -----------------------------------------------------------------
    def bring_up(self, timeout_s: float = 120.0) -> None:
        """Heartbeat, streams, GUIDED, arm (retried), takeoff: until every vehicle is READY."""
        self._call(self._bring_up(timeout_s))

    async def _bring_up(self, timeout_s: float) -> None:
        t0 = time.monotonic()
        if self.lockstep:  # the first exchange at time 0, before any advance: else it races the clock
            await self._until(every(len(self.sessions), lambda i: self.sessions[i].mirror.sysid is not None), 1.0)
            self._flush_all()
            await self._answers(1.0)  # a fleet just launched may take longer than the usual grace
        while not all(s.ready for s in self.sessions):
            failed = [s.error for s in self.sessions if s.phase is Phase.FAILED]
            if failed:
                raise LinkError("; ".join(failed))
            if time.monotonic() - t0 > timeout_s:
                raise LinkError("bring-up timed out: " + ", ".join(f"{s.name}: {s.status}" for s in self.sessions))
            if self.lockstep:
                self._stream()
                await self._advance(100)
                self._flush_all()  # retries and heartbeats fall due in vehicle time
                await self._answers()
            else:
                await self._until(lambda: all(s.ready for s in self.sessions), 0.1)
        await self._begin_slots()

    async def _answers(self, grace_s: float | None = None) -> None:
        """Lockstep: wait for the answers to what was just sent (the vehicles answer at once, at
        this instant of their time), so the next advance never overtakes an ACK: bring-up
        then takes the same vehicle time on every run, whatever the wall clock does."""
        ss = self.sessions
        if await self._until(every(len(ss), lambda i: not ss[i].unanswered), grace_s or self.sample_grace_s):
            await asyncio.sleep(0)  # the slice's telemetry, sent before the ACK, is read in this pass
        else:
            for s in self.sessions:
                s.forget_unanswered()  # an ACK lost on the way: the retry timers take over

    async def _ask_all(self, ask, counters, done, wait_s: float, sessions=None) -> bool:
        """Snapshot each vehicle's ``counters(s)``, ``ask(s)`` (its commands), flush, and wait
        until ``done(s, before)`` holds for every one; on a timeout the unanswered ACKs are
        forgotten (lost on the way), so they hold up no later wait. True if all answered."""
        sessions = self.sessions if sessions is None else sessions
        before = [counters(s) for s in sessions]
        for s, link in zip(self.sessions, self._links):
            if s in sessions:
                ask(s)
                link.flush()
        if await self._until(every(len(sessions), lambda i: done(sessions[i], before[i])), wait_s):
            return True
        for s in sessions:
            s.forget_unanswered()
        return False

    def begin_slots(self) -> None:
        """Streams as slots want them (``_begin_slots``), for a caller that only mirrors."""
        self._call(self._begin_slots())

    async def _begin_slots(self) -> None:
        """Slots begin (after bring-up, homing or a rejoin): the position stream at one a slot,
        with the rate reports that bring-up and homing turned off (no slot of theirs reads
        them). In lockstep the stream restarts, so its samples land on the next slots' ends.
        Free-running, the slot grid follows the samples, so a stream already at one a slot is
        left running: a restart would stretch the first slot by the time since its last sample."""
        restart = self.lockstep or self._per_slot != 1
        await self._position_rate(1, reports=True, position=restart)
        self.sync.realign()
        await self._mark("slots")

    # -- costs by phase ----------------------------------------------------------------------
    def readings(self) -> list[tuple[float, float]]:
        """Per vehicle: (sync bytes both ways, battery energy since first contact), cumulative."""
        return [(s.traffic.total_bytes, e0 + s.energy_j) for s, e0 in zip(self.sessions, self._energy_before)]

    def answer_wait_s(self, free_s: float) -> float:
        """How long to wait for the ACKs of commands just sent. Lockstep vehicles answer at once,
        at this instant of their time, so past a few graces the command or its ACK was lost:
        a 2 s wait for each of those, on a link that loses 1 datagram in 5, was most of a
        lossy run's wall time. Free-running, ``free_s``."""
        return 4 * self.sample_grace_s if self.lockstep else free_s

    async def _mark(self, phase: str, fresh: bool = True) -> None:
        """A phase boundary: ask every vehicle for its battery now and book the phase that ends."""
        if fresh:
            await self._ask_all(lambda s: s.command(m.MAV_CMD_REQUEST_MESSAGE, m.MAVLINK_MSG_ID_BATTERY_STATUS),
                                lambda s: s.traffic.by_type_in["BATTERY_STATUS"],
                                lambda s, b: s.traffic.by_type_in["BATTERY_STATUS"] > b and not s.unanswered,
                                self.answer_wait_s(1.0))
        self.ledger.switch(phase, self.readings())

    # -- the slot ------------------------------------------------------------------------------
    def step(self, velocities_ned: list[tuple[float, float, float]]) -> None:
        """One slot: a velocity set-point per vehicle, tau of vehicle time, fresh samples."""
        self._call(self._step(velocities_ned), timeout=self.slot_timeout_s + self.tau_s + 5)

    async def _step(self, velocities_ned) -> None:
        # one datagram per vehicle: the set-point, plus the GCS heartbeat when it is due
        for s, link, v in zip(self.sessions, self._links, velocities_ned):
            if s.cfg.fence is not None:  # never a set-point that leaves the vehicle's own fence
                v, scaled = guard(s.mirror.ned, v, self.tau_s, s.cfg.fence[0])
                self.fence_guarded += scaled
            s.send_velocity(*v)
            link.flush()
        self._stream(fresh=True)
        sync = self.sync
        if self.lockstep:
            await self._advance_slot(sync.tau_ms)
            sync.begin_lockstep(self.clock.time_ms)
            wait = self.sample_grace_s  # the samples were sent before the ACK: only loss delays them
        else:  # real time: wait for each sample, or until its vehicle has been silent too long
            wall = time.monotonic()
            sync.begin_free(self.mirrors, [int(c.lead(wall) * 1000) for c in self.clocks])
            wait = self._free_wait_s()
        ss = self.sessions
        await self._until(every(len(ss), lambda i: sync.sampled(i, ss[i].mirror) or ss[i].lost(self.session_now(i))), wait)
        sync.finish(self.mirrors)
        self._check_alive()

    # -- reading -------------------------------------------------------------------------------
    @property
    def mirrors(self):
        return [s.mirror for s in self.sessions]

    def cost_split(self) -> dict:
        """Traffic and energy per phase (``cost_phases.PHASES``), summing to the totals."""
        return self.ledger.split(self.readings())

    def close(self, land: bool = True, ack_timeout_s: float = 1.0) -> None:
        """With ``land``, ask each vehicle for a BATTERY_STATUS now (REQUEST_MESSAGE), send
        NAV_LAND, and wait (up to ``ack_timeout_s``) for the sample and the ACK before closing.
        The priced period ends there: its energy is the battery's at its end, not up to five
        slots old, and its bytes are what the wire carried and the .tlog holds, ACK included."""
        if self._closed:
            return
        self._closed = True

        async def shut():
            if land:
                bytes_before = [b for b, _ in self.readings()]

                def ask(s) -> None:
                    s.stop_setpoints()
                    s.command(m.MAV_CMD_REQUEST_MESSAGE, m.MAVLINK_MSG_ID_BATTERY_STATUS)
                    s.command(m.MAV_CMD_NAV_LAND)

                await self._ask_all(ask, lambda s: (s.acks[m.MAV_CMD_NAV_LAND], s.traffic.by_type_in["BATTERY_STATUS"]),
                                    lambda s, b: s.acks[m.MAV_CMD_NAV_LAND] > b[0] and s.traffic.by_type_in["BATTERY_STATUS"] > b[1],
                                    ack_timeout_s, [s for s in self.sessions if s.mirror.sysid is not None])
                # the phase that was flying ends on the closing battery sample; landing is the exchange
                self.ledger.switch("landing", [(b, e) for b, (_, e) in zip(bytes_before, self.readings())])
            for task in (getattr(self, "_ticker", None), getattr(self, "_streamer", None)):
                if task:
                    task.cancel()
            for link in self._links:
                link.close()
            if getattr(self, "_clock_transport", None):
                self._clock_transport.close()

        try:
            if self._host.alive:
                self._call(shut(), timeout=5)
        finally:
            self._host.stop()
            for w in self.logs:
                w.close()
