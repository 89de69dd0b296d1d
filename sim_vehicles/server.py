"""asyncio UDP host for a whole fleet in one process: the thin adapter around the cores.

Frames due together travel in one datagram (up to 1200 bytes), as ArduPilot packs them.
Vehicle k listens on ``host:base_port+k-1``. Past ``FLEET_SIZE`` vehicles the process hosts
several fleets, each its own system-id space (vehicle k is system ``(k-1) % 250 + 1`` of
fleet ``(k-1) // 250``), all on the one lockstep clock; a ground station tells them apart
by port, as it would two SITL instances. A vehicle streams to every address that talked to it
in the last ``PEER_TIMEOUT_S`` (at most ``MAX_PEERS``), plus the fixed ``--out`` addresses,
as ArduPilot SITL does. In lockstep the simulator component listens on ``clock_port``.
"""

from __future__ import annotations

import asyncio
import socket
import time
from collections import OrderedDict
from pathlib import Path

from .clock import LockstepClock, RealTimeClock, parse_advance
from .fleet_config import FleetConfig
from .impair import ImpairedPath
from .modes import FLAVOURS
from .vehicle import COMPID, DEFAULT_LINK, Vehicle
from .wire.codec import FrameCodec, coalesce
from .wire.datagram import CallbackDatagrams
from .wire.dialect import CMD_LOCKSTEP_ADVANCE, SIM_COMPID, SIM_SYSID
from .wire.dialect import mavlink as m
from .wire.rate_report import RATE_COMPID
from .wire.signing import Signing
from .wire.tlog_write import TlogWriter
from .world import load_world
from .world.packaged import packaged_scenarios

PEER_TIMEOUT_S = 60.0
MAX_PEERS = 8
IDLE_TICK_S = 0.02
LOCKSTEP_EPOCH_US = 1_767_225_600_000_000  # 2026-01-01T00:00Z: a fixed epoch keeps lockstep byte-identical


RCVBUF_BYTES = 1 << 20
"""Each vehicle socket's receive buffer. Linux's default (208 KB) holds about 200 datagrams:
a ground station's flood, or a burst while the loaded host stalls this process for 0.1 s,
overflowed it and the kernel dropped clean commands with it (scripts/fuzz.py under load).
The kernel caps the request at net.core.rmem_max and spends the memory only on a backlog."""


def _bound_socket(host: str, port: int) -> socket.socket:
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, RCVBUF_BYTES)
    try:
        sock.bind((host, port))
    except OSError as exc:
        sock.close()
        raise OSError(exc.errno, f"cannot bind UDP {host}:{port}: {exc.strerror}") from None
    sock.setblocking(False)
    return sock


class Slot:
    """One vehicle with its codec, socket and peers, and each link's own encoders."""

    def __init__(self, vehicle: Vehicle, signing: Signing | None = None, signing_factory=lambda: None) -> None:
        self.vehicle = vehicle
        self.codec = FrameCodec(vehicle.sysid, COMPID, signing)
        """Decodes what arrives (every link: one socket)."""
        self._signing = signing_factory
        self.links: dict[tuple, tuple[FrameCodec, FrameCodec | None]] = {}
        """Per destination: the autopilot's and the payload component's encoders, each link
        with its own sequence numbers, as each ArduPilot channel has (so a ground station
        never sees another link's frames as a gap)."""
        self.closed_out = [0, 0]
        """Frames and bytes sent on links since closed."""
        self.endpoint: CallbackDatagrams | None = None
        self.sock: socket.socket | None = None
        self.peers: OrderedDict[tuple, float] = OrderedDict()
        self.log: TlogWriter | None = None
        self.uplink: ImpairedPath | None = None
        self.downlink: ImpairedPath | None = None
        self.next_us: float = 0.0
        """The vehicle's next event as of its last tick (only input moves it, and input ticks).
        Why cached: the real-time loop passes over every vehicle at each wake, and asking each
        vehicle anew (its streams' and autopilot's next times) was what capped one process at
        about 250 vehicles at 10 Hz."""

    def encoders(self, addr) -> tuple[FrameCodec, FrameCodec | None]:
        if addr not in self.links:
            v = self.vehicle
            self.links[addr] = (FrameCodec(v.sysid, COMPID, self._signing()),
                                FrameCodec(v.sysid, RATE_COMPID, self._signing()) if v.world is not None else None)
        return self.links[addr]

    def close(self, addr) -> None:
        """A peer gone quiet: its link's streams end with it."""
        self.vehicle.close_link(addr)
        for codec in self.links.pop(addr, ()):
            if codec is not None:
                self.closed_out[0] += codec.frames_out
                self.closed_out[1] += codec.bytes_out

    def sent(self) -> tuple[int, int]:
        """(frames, bytes) sent on every link so far."""
        codecs = [c for pair in self.links.values() for c in pair if c is not None]
        return (self.closed_out[0] + sum(c.frames_out for c in codecs), self.closed_out[1] + sum(c.bytes_out for c in codecs))


class Fleet:
    """Hosts the vehicles on UDP; ``async with Fleet(cfg) as fleet: await fleet.run()``."""

    def __init__(self, cfg: FleetConfig) -> None:
        self.cfg = cfg
        # free-running vehicles boot at first contact unless --out streams them from launch (as
        # SITL's serial ports do): a twin that connects 3 s after launch at 20x would otherwise
        # meet vehicles 60 s into their boot, and price a bring-up 40 % lighter than at 5x
        self.clock = LockstepClock() if cfg.lockstep else RealTimeClock(cfg.speedup, held=not cfg.outs)
        epoch = LOCKSTEP_EPOCH_US if cfg.lockstep else int(time.time() * 1e6)
        self.epoch_us = epoch  # log timestamps are vehicle time: epoch + clock
        # signing time is the wall clock at start plus vehicle time (never the fixed lockstep
        # epoch: a ground station would take months-old timestamps for a replay)
        self._sign_epoch = int(time.time() * 1e6)
        signing = (lambda: Signing(cfg.signing_key, lambda: self._sign_epoch + self.clock.now_us())) if cfg.signing_key else (lambda: None)
        world = load_world(cfg.world, packaged_scenarios()) if cfg.world else None
        # a later fleet's vehicle draws its own sensor noise: its seed names the fleet
        self.slots = [
            Slot(Vehicle(sysid, flavour=FLAVOURS[cfg.flavour_of(sysid)], home=cfg.home, seed=cfg.seed if not f else f"{cfg.seed}/{f}",
                         params=dict(cfg.params), epoch_unix_us=epoch, allow=frozenset(cfg.allow_sysids) if cfg.allow_sysids else None, world=world),
                 signing(), signing)
            for f, sysid in map(cfg.placed, range(1, cfg.count + 1))
        ]
        for slot in self.slots:  # one link per --out address from the start, then one per peer heard
            slot.vehicle.close_link(DEFAULT_LINK)
            for out in cfg.outs:
                slot.vehicle.open_link(out)
        self.sim_codec = FrameCodec(SIM_SYSID, SIM_COMPID, signing())
        self._sim_endpoint: CallbackDatagrams | None = None
        self._wake = asyncio.Event()
        self._stopped = asyncio.Event()
        self.errors: list[str] = []

    async def __aenter__(self) -> Fleet:
        loop = asyncio.get_running_loop()
        try:
            for i, slot in enumerate(self.slots):
                slot.sock = _bound_socket(self.cfg.host, self.cfg.base_port + i)
                _, slot.endpoint = await loop.create_datagram_endpoint(
                    lambda s=slot: CallbackDatagrams(lambda d, a, s=s: self._arrive(s, d, a)),
                    sock=slot.sock,
                )
            if self.cfg.impair.active:
                for k, slot in enumerate(self.slots, 1):  # k: the vehicle's place (its system id in the first fleet)
                    slot.uplink = ImpairedPath(self.cfg.impair, f"up:{k}")
                    slot.downlink = ImpairedPath(self.cfg.impair, f"down:{k}")
            if self.cfg.log_dir is not None:
                for i, slot in enumerate(self.slots):
                    slot.log = TlogWriter(Path(self.cfg.log_dir) / self._log_name(i + 1))
            if self.cfg.lockstep:
                _, self._sim_endpoint = await loop.create_datagram_endpoint(
                    lambda: CallbackDatagrams(self._on_sim_datagram),
                    sock=_bound_socket(self.cfg.host, self.cfg.resolved_clock_port),
                )
        except OSError:
            self.close()
            raise
        return self

    async def __aexit__(self, *exc) -> None:
        self.close()

    def close(self) -> None:
        self.stop()
        for ep in [s.endpoint for s in self.slots] + [self._sim_endpoint]:
            if ep is not None and ep.transport is not None:
                ep.transport.close()
        for slot in self.slots:
            if slot.log is not None:
                slot.log.close()

    def stop(self) -> None:
        self._stopped.set()
        self._wake.set()

    # -- I/O -------------------------------------------------------------------------------
    def _flush(self, slot: Slot, now_us: int) -> None:
        pairs = slot.vehicle.tick_links(now_us)
        if not self.cfg.lockstep:  # only the real-time loop reads it; lockstep ticks every vehicle at each advance
            slot.next_us = slot.vehicle.next_event_us()
        if not pairs or slot.endpoint is None or slot.endpoint.transport is None:
            return
        wall = time.monotonic()
        while slot.peers and wall - next(iter(slot.peers.values())) > PEER_TIMEOUT_S:
            self._forget(slot, slot.peers.popitem(last=False)[0])
        tx = slot.endpoint.transport
        for addr in dict.fromkeys([*self.cfg.outs, *slot.peers]):  # each link hears its own streams and replies
            msgs = [msg for msg, link in pairs if link is None or link == addr]
            if not msgs:
                continue
            codec, payload_codec = slot.encoders(addr)
            frames = [(payload_codec if getattr(msg, "sender_compid", COMPID) == RATE_COMPID else codec).encode(msg) for msg in msgs]
            if slot.log is not None:  # what each link carried
                for fr in frames:
                    slot.log.write(self.epoch_us + now_us, fr)
            for buf in coalesce(frames):
                self._send(slot, tx, buf, addr)

    def _forget(self, slot: Slot, addr) -> None:
        if addr not in self.cfg.outs:
            slot.close(addr)

    def _boot(self) -> None:
        """First contact: the vehicles' time starts now, and every wall-clock epoch with it."""
        held_us = int(time.time() * 1e6) - self._sign_epoch
        self.clock.start()
        self.epoch_us += held_us
        self._sign_epoch += held_us
        for s in self.slots:
            s.vehicle.epoch_unix_us += held_us

    def _send(self, slot: Slot, tx, buf: bytes, addr) -> None:
        if slot.downlink is None:
            tx.sendto(buf, addr)
            return
        for delay, d in slot.downlink.plan(buf):
            if delay <= 0:
                tx.sendto(d, addr)
            else:
                asyncio.get_running_loop().call_later(delay, lambda d=d: tx.is_closing() or tx.sendto(d, addr))

    def _arrive(self, slot: Slot, data: bytes, addr) -> None:
        """A datagram off the wire, through the lossy uplink when there is one."""
        if slot.uplink is None:
            self._on_vehicle_datagram(slot, data, addr)
            return
        for delay, d in slot.uplink.plan(data):
            if delay <= 0:
                self._on_vehicle_datagram(slot, d, addr)
            else:
                asyncio.get_running_loop().call_later(delay, self._on_vehicle_datagram, slot, d, addr)

    def _on_vehicle_datagram(self, slot: Slot, data: bytes, addr) -> None:
        # No routing between vehicles: pymavlink's udpin and QGC send each frame to every
        # peer, so the addressed vehicle gets its own copy; forwarding would duplicate it.
        msgs = slot.codec.decode(data)
        if not msgs:
            return  # garbage does not make a peer
        if isinstance(self.clock, RealTimeClock) and self.clock.held:
            self._boot()
        slot.peers.pop(addr, None)
        slot.peers[addr] = time.monotonic()
        while len(slot.peers) > MAX_PEERS:
            self._forget(slot, slot.peers.popitem(last=False)[0])
        now = self.clock.now_us()
        for msg in msgs:
            if slot.log is not None:
                slot.log.write(self.epoch_us + now, msg.get_msgbuf())
            try:
                slot.vehicle.receive(msg, now, link=addr)
            except Exception as exc:  # a client must never take the fleet down
                slot.vehicle.ignored["handler_error"] += 1
                self.errors.append(f"vehicle {slot.vehicle.sysid}: {type(exc).__name__}: {exc}")
        self._flush(slot, now)
        self._wake.set()

    def _on_sim_datagram(self, data: bytes, addr) -> None:
        for msg in self.sim_codec.decode(data):
            dt_us, result = parse_advance(msg)
            if dt_us is None and result == m.MAV_RESULT_UNSUPPORTED and msg.get_type() != "COMMAND_LONG":
                continue
            if dt_us is not None:
                self.advance(dt_us)
            ack = m.MAVLink_command_ack_message(
                getattr(msg, "command", 0), result, 0, self.clock.now_us() // 1000,
                msg.get_srcSystem(), msg.get_srcComponent(),
            )
            self._sim_endpoint.transport.sendto(self.sim_codec.encode(ack), addr)

    def _drain_pending(self) -> None:
        """Read what already waits on every vehicle socket, so a frame the client sent before
        its advance request takes effect before the step (exact on loopback, where a
        datagram is queued by the time sendto returns)."""
        for slot in self.slots:
            while slot.sock is not None:
                try:
                    data, addr = slot.sock.recvfrom(65536)
                except (BlockingIOError, InterruptedError):
                    break
                except OSError:
                    break
                self._arrive(slot, data, addr)

    def _log_name(self, k: int) -> str:
        fleet, sysid = self.cfg.placed(k)
        return f"vehicle-{sysid}.tlog" if not fleet else f"fleet{fleet + 1}-vehicle-{sysid}.tlog"

    def advance(self, dt_us: int) -> int:
        """Lockstep: move every vehicle to now + dt and send what fell due, then return now."""
        self._drain_pending()
        now = self.clock.advance(dt_us)
        for slot in self.slots:
            self._flush(slot, now)
        return now

    async def run(self) -> None:
        """Real time: wake for each vehicle's next event. Lockstep: wait for advances."""
        if self.cfg.lockstep:
            await self._stopped.wait()
            return
        while not self._stopped.is_set():
            now = self.clock.now_us()
            nxt = float("inf")
            for slot in self.slots:
                if slot.next_us <= now:
                    self._flush(slot, now)
                if slot.next_us < nxt:
                    nxt = slot.next_us
            self._wake.clear()
            try:
                await asyncio.wait_for(self._wake.wait(), min(self.clock.wall_seconds_until(nxt), IDLE_TICK_S))
            except asyncio.TimeoutError:
                pass

    def summary(self) -> dict:
        return {
            "vehicles": [
                {
                    "sysid": s.vehicle.sysid,
                    "fleet": self.cfg.placed(i + 1)[0] + 1,
                    "frames_in": s.codec.frames_in,
                    "frames_in_v1": s.codec.frames_in_v1,
                    "frames_out": s.sent()[0],
                    "bytes_in": s.codec.bytes_in,
                    "bytes_out": s.sent()[1],
                    "rejected": dict(s.codec.rejects.by_reason),
                    "ignored": dict(s.vehicle.ignored),
                    **({"impaired_up": s.uplink.counts(), "impaired_down": s.downlink.counts()} if s.uplink else {}),
                }
                for i, s in enumerate(self.slots)
            ],
            "sim_component": {"frames_in": self.sim_codec.frames_in, "rejected": dict(self.sim_codec.rejects.by_reason)},
            "handler_errors": self.errors[-20:],
        }


__all__ = ["Fleet", "FleetConfig", "CMD_LOCKSTEP_ADVANCE"]
