"""Client of the fleet simulator's lockstep clock (sim_vehicles --lockstep), sans-IO.

The request is COMMAND_LONG MAV_CMD_USER_1 to system 250 / component 25 with param1 = dt in
ms; the ACK's result_param2 is the new time in ms. Its bytes are counted apart from the
vehicles' synchronisation traffic: a real aircraft has no such channel.
"""

from __future__ import annotations

from mavtwin.link.traffic import Traffic
from sim_vehicles.wire.codec import FrameCodec
from sim_vehicles.wire.dialect import CMD_LOCKSTEP_ADVANCE, SIM_COMPID, SIM_SYSID
from sim_vehicles.wire.dialect import mavlink as m
from sim_vehicles.wire.signing import Signing


class LockstepClock:
    def __init__(self, gcs_sysid: int = 255, gcs_compid: int = 190, signing: Signing | None = None) -> None:
        self.codec = FrameCodec(gcs_sysid, gcs_compid, signing)
        self.traffic = Traffic()
        self.time_ms: int | None = None
        self.acks = 0
        self.refused = 0

    def advance_request(self, dt_ms: float) -> bytes:
        msg = m.MAVLink_command_long_message(SIM_SYSID, SIM_COMPID, CMD_LOCKSTEP_ADVANCE, 0, dt_ms, 0, 0, 0, 0, 0, 0)
        buf = self.codec.encode(msg)
        self.traffic.message_out(msg, len(buf))
        return buf

    def receive_datagram(self, data: bytes) -> bool:
        """True when this datagram carried the advance's ACK."""
        self.traffic.datagram_in(len(data))
        got = False
        for msg in self.codec.decode(data):
            self.traffic.message_in(msg)
            if msg.get_type() == "COMMAND_ACK" and msg.command == CMD_LOCKSTEP_ADVANCE:
                if msg.result == m.MAV_RESULT_ACCEPTED:
                    self.time_ms = msg.result_param2
                else:
                    self.refused += 1
                self.acks += 1
                got = True
        return got
