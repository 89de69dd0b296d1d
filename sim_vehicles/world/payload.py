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
from ..wire.signing import Signing
from .truth import World

RATES = m.MAVLINK_MSG_ID_DEBUG_FLOAT_ARRAY


@dataclass
class Relayed:
    to_vehicle: list[bytes] = field(default_factory=list)
    to_twin: list[bytes] = field(default_factory=list)


class RatePayload:
    def __init__(self, world: World, signing: Signing | None = None) -> None:
        self.world = world
        self.signing = signing
        self.sysid: int | None = None
        self.interval_us: int | None = None
        self.next_us = 0
        self.reports = 0
        self._rx = FrameCodec(0, 0)  # reads what passes (signed or not: the ends check their own)
        self._tx: FrameCodec | None = None

    def _codec(self) -> FrameCodec:
        if self._tx is None:
            self._tx = FrameCodec(self.sysid, rate_report.RATE_COMPID, self.signing)
        return self._tx

    def from_vehicle(self, data: bytes) -> Relayed:
        out = Relayed(to_twin=[data])
        for msg in self._rx.decode(data):
            src, comp = msg.get_srcSystem(), msg.get_srcComponent()
            kind = msg.get_msgId()
            if kind == m.MAVLINK_MSG_ID_HEARTBEAT and comp == 1 and self.sysid is None and msg.type != m.MAV_TYPE_GCS:
                self.sysid = src
            if kind != m.MAVLINK_MSG_ID_LOCAL_POSITION_NED or src != self.sysid or comp != 1 or self.interval_us is None:
                continue
            t_us = msg.time_boot_ms * 1000
            if t_us + self.interval_us // 2 < self.next_us:
                continue  # the report rides with the position sample nearest its due time
            self.next_us = max(self.next_us + self.interval_us, t_us + self.interval_us // 2)
            rates = self.world.rates_at_ned(msg.x, msg.y, msg.z)
            out.to_twin += [self._codec().encode(r) for r in rate_report.encode(t_us, rates)]
            self.reports += 1
        return out

    def from_twin(self, data: bytes) -> Relayed:
        out = Relayed(to_vehicle=[data])
        for msg in self._rx.decode(data):
            if (msg.get_msgId() != m.MAVLINK_MSG_ID_COMMAND_LONG or self.sysid is None or msg.target_system != self.sysid
                    or msg.target_component != rate_report.RATE_COMPID):
                continue
            result = m.MAV_RESULT_UNSUPPORTED
            if msg.command == m.MAV_CMD_SET_MESSAGE_INTERVAL and msg.param1 == RATES:
                if msg.param2 in (-1, 0):
                    self.interval_us, result = None, m.MAV_RESULT_ACCEPTED
                elif 0 < msg.param2 <= 60e6:
                    self.interval_us, self.next_us, result = int(msg.param2), 0, m.MAV_RESULT_ACCEPTED
                else:
                    result = m.MAV_RESULT_DENIED
            ack = m.MAVLink_command_ack_message(msg.command, result, 0, 0, msg.get_srcSystem(), msg.get_srcComponent())
            out.to_twin.append(self._codec().encode(ack))
        return out
