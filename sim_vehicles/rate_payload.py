"""The payload component aboard a simulated vehicle: the radio that measures each user's rate
where the vehicle truly is, and reports it from its own component id. (``world/payload.py``
is the same radio beside a vehicle that is not the simulator.)"""

from __future__ import annotations

from . import commands
from .autopilot import ACCEPTED
from .wire import rate_report
from .wire.dialect import mavlink as m

RATES = m.MAVLINK_MSG_ID_DEBUG_FLOAT_ARRAY


def report(v) -> list[m.MAVLink_message]:
    """What the payload measures now, from the vehicle's true position (none before the
    position estimate, as LOCAL_POSITION_NED)."""
    if not v.autopilot.local_ready(v.now_us):
        return []
    s = v.state
    out = rate_report.encode(v.now_us, v.world.rates_at_ned(s.x, s.y, s.z))
    for msg in out:
        msg.sender_compid = rate_report.RATE_COMPID
    return out


def command(v, msg) -> None:
    """SET_MESSAGE_INTERVAL and REQUEST_MESSAGE for its one message; anything else is ignored
    or unsupported. Replies go to the link that asked."""
    if msg.get_msgId() != m.MAVLINK_MSG_ID_COMMAND_LONG:
        v.ignored[f"payload:{msg.get_type()}"] += 1
        return
    ours = msg.param1 == RATES
    if msg.command == m.MAV_CMD_SET_MESSAGE_INTERVAL and ours and msg.param2 in (-1, 0):
        v.streams.set(RATES, None, v.now_us)
        result = ACCEPTED
    elif msg.command == m.MAV_CMD_SET_MESSAGE_INTERVAL and ours and 0 < msg.param2 <= 60e6:
        v.streams.set(RATES, int(msg.param2), v.now_us)
        result = ACCEPTED
    elif msg.command == m.MAV_CMD_REQUEST_MESSAGE and ours:
        out = report(v)
        for frame in out:
            v.send(frame)
        result = ACCEPTED if out else commands.FAILED
    else:
        result = commands.UNSUPPORTED
    ack = m.MAVLink_command_ack_message(msg.command, result, 0, 0, msg.get_srcSystem(), msg.get_srcComponent())
    ack.sender_compid = rate_report.RATE_COMPID
    v.send(ack)
