"""The payload component aboard a simulated vehicle: the radio that measures each user's rate
where the vehicle truly is, and reports it from its own component id. Its protocol is
``wire/rate_component.py``'s, shared with ``world/payload.py`` (the same radio beside a
vehicle that is not the simulator); this is the simulator's adapter."""

from __future__ import annotations

from .wire import rate_report
from .wire.dialect import mavlink as m
from .wire.rate_component import RateComponent
from .wire.rate_report import RATES


def report(v) -> list[m.MAVLink_message]:
    """What the payload measures now, from the vehicle's true position (none before the
    position estimate, as LOCAL_POSITION_NED)."""
    if not v.autopilot.local_ready(v.now_us):
        return []
    s = v.state
    v.rates.bits = 4 if v.params["SIM_RPT_BITS"] <= 4 else 8
    out = v.rates.encode(v.now_us, v.world.rates_at_ned(s.x, s.y, s.z))
    for msg in out:
        msg.sender_compid = rate_report.RATE_COMPID
    return out


def command(v, component: RateComponent, msg) -> None:
    """A command for the payload component; the ACK, then any report, go to the link that asked."""
    if msg.get_msgId() != m.MAVLINK_MSG_ID_COMMAND_LONG:
        v.ignored[f"payload:{msg.get_type()}"] += 1
        return
    reply = component.command(msg, lambda: report(v))
    if reply.interval_changed:
        v.streams.set(RATES, component.interval_us, v.now_us)
    ack = component.ack(msg, reply)
    ack.sender_compid = rate_report.RATE_COMPID
    v.send(ack)
    for frame in reply.reports:
        v.send(frame)
