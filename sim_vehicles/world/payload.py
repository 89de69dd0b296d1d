"""A rate-measuring payload for a vehicle that is not the simulator (ArduPilot or PX4 SITL, a
real aircraft's companion computer stand-in), sans-IO: a relay between the vehicle and the
twin that forwards every datagram both ways unchanged, follows the vehicle's position from
its own LOCAL_POSITION_NED, and adds the vehicle's rate reports as its payload component
(``RATE_COMPID``), at the interval the twin asks that component for. So the twin's code is
the same for every vehicle, and the reports are counted, logged and signed like any frame.

``from_vehicle(data)`` and ``from_twin(data)`` each return what to send on: the datagram
itself (always forwarded) and the payload's own frames for the twin.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from ..wire import rate_report
from ..wire.codec import FrameCodec
from ..wire.dialect import mavlink as m
from ..wire.rate_component import RateComponent
from ..wire.signing import Signing
from .truth import World

AUTOPILOT = m.MAV_COMP_ID_AUTOPILOT1


@dataclass
class Relayed:
    to_vehicle: list[bytes] = field(default_factory=list)
    to_twin: list[bytes] = field(default_factory=list)


class RatePayload:
    """The relay's adapter around the payload component's protocol (``wire/rate_component.py``,
    the simulator's too): the stream rides with the vehicle's position samples."""

    def __init__(self, world: World, signing: Signing | None = None) -> None:
        self.world = world
        self.signing = signing
        self.sysid: int | None = None
        self.component = RateComponent()
        self.next_us = 0
        self.reports = 0
        self.last = None
        """The vehicle's newest LOCAL_POSITION_NED (what REQUEST_MESSAGE measures from)."""
        self._rx = FrameCodec(0, 0)  # reads what passes (signed or not: the ends check their own)
        self._tx: FrameCodec | None = None

    @property
    def interval_us(self) -> int | None:
        return self.component.interval_us

    def _codec(self) -> FrameCodec:
        if self._tx is None:
            self._tx = FrameCodec(self.sysid, rate_report.RATE_COMPID, self.signing)
        return self._tx

    def _measure(self, pos) -> list:
        return self.component.encode(pos.time_boot_ms * 1000, self.world.rates_at_ned(pos.x, pos.y, pos.z))

    def from_vehicle(self, data: bytes) -> Relayed:
        out = Relayed(to_twin=[data])
        for msg in self._rx.decode(data):
            src, comp = msg.get_srcSystem(), msg.get_srcComponent()
            kind = msg.get_msgId()
            if kind == m.MAVLINK_MSG_ID_HEARTBEAT and comp == AUTOPILOT and self.sysid is None and msg.type != m.MAV_TYPE_GCS:
                self.sysid = src
            if kind != m.MAVLINK_MSG_ID_LOCAL_POSITION_NED or src != self.sysid or comp != AUTOPILOT:
                continue
            self.last = msg
            interval = self.interval_us
            if interval is None:
                continue
            t_us = msg.time_boot_ms * 1000
            if t_us + interval // 2 < self.next_us:
                continue  # the report rides with the position sample nearest its due time
            self.next_us = max(self.next_us + interval, t_us + interval // 2)
            out.to_twin += [self._codec().encode(r) for r in self._measure(msg)]
            self.reports += 1
        return out

    def from_twin(self, data: bytes) -> Relayed:
        out = Relayed(to_vehicle=[data])
        for msg in self._rx.decode(data):
            if (msg.get_msgId() != m.MAVLINK_MSG_ID_COMMAND_LONG or self.sysid is None or msg.target_system != self.sysid
                    or msg.target_component != rate_report.RATE_COMPID):
                continue
            reply = self.component.command(msg, lambda: self._measure(self.last) if self.last is not None else [])
            if reply.interval_changed:
                self.next_us = 0
            out.to_twin.append(self._codec().encode(self.component.ack(msg, reply)))
            out.to_twin += [self._codec().encode(r) for r in reply.reports]
        return out
