"""The rate-report payload component's protocol, sans-IO: the one state machine behind both
the simulator's payload (``sim_vehicles/rate_payload.py``) and ``radio-world``'s relay
(``sim_vehicles/world/payload.py``), so they answer as one.

It takes a COMMAND_LONG addressed to the component (``rate_report.RATE_COMPID``) and says
what to answer, as ``Reply``: the COMMAND_ACK's result, the report frames to send after it,
and whether the stream's interval changed (the adapter then reschedules it). It knows two
commands, and only for a report's message: ``rate_report.RATES`` (DEBUG_FLOAT_ARRAY, the float
format) or ``compact_report.REPORT`` (TUNNEL, the compact one). The format asked for last is
the one streamed and requested, sent to the station that asked:

- MAV_CMD_SET_MESSAGE_INTERVAL: param2 -1 or 0 stops the stream (the report has no default
  rate), (0, ``MAX_INTERVAL_US``] sets it, ACCEPTED; any other interval, NaN included, is
  DENIED, as the autopilot's own SET_MESSAGE_INTERVAL answers a bad interval.
- MAV_CMD_REQUEST_MESSAGE: one report now, ACCEPTED; FAILED where there is nothing to measure
  from yet (no position estimate).

Anything else, and either command for another message, is UNSUPPORTED.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable

from . import compact_report, rate_report
from .dialect import MAX_INTERVAL_US
from .dialect import mavlink as m
from .rate_report import RATES


@dataclass
class Reply:
    result: int
    reports: list = field(default_factory=list)
    """Report chunks to send after the ACK (REQUEST_MESSAGE)."""
    interval_changed: bool = False


FORMATS = (RATES, compact_report.REPORT)


@dataclass
class RateComponent:
    interval_us: int | None = None
    """The report stream's interval (None: not streamed)."""
    msg_id: int = RATES
    """The format asked for last (a message id of ``FORMATS``)."""
    target: tuple[int, int] = (0, 0)
    """Who asked for it (system, component): a compact report is addressed there."""
    bits: int = 4
    """The compact format's bits per rate (the vehicle's choice; the decoder reads it)."""

    def encode(self, time_us: int, rates) -> list:
        """One report, in the format asked for, as its frames."""
        if self.msg_id == compact_report.REPORT:
            return compact_report.encode(time_us // 1000, rates, self.bits, self.target)
        return rate_report.encode(time_us, rates)

    def command(self, msg, measure: Callable[[], list]) -> Reply:
        """``msg``: a COMMAND_LONG for this component; ``measure()``: the report now, as its
        chunks ([] where nothing can be measured yet), made with ``encode``."""
        ours = msg.param1 in FORMATS
        if ours and msg.command in (m.MAV_CMD_SET_MESSAGE_INTERVAL, m.MAV_CMD_REQUEST_MESSAGE):
            self.msg_id, self.target = int(msg.param1), (msg.get_srcSystem(), msg.get_srcComponent())
        if msg.command == m.MAV_CMD_SET_MESSAGE_INTERVAL and ours:
            p2 = msg.param2
            if p2 in (-1, 0):
                self.interval_us = None
            elif math.isfinite(p2) and 0 < p2 <= MAX_INTERVAL_US:
                self.interval_us = int(p2)
            else:
                return Reply(m.MAV_RESULT_DENIED)
            return Reply(m.MAV_RESULT_ACCEPTED, interval_changed=True)
        if msg.command == m.MAV_CMD_REQUEST_MESSAGE and ours:
            out = measure()
            return Reply(m.MAV_RESULT_ACCEPTED if out else m.MAV_RESULT_FAILED, out)
        return Reply(m.MAV_RESULT_UNSUPPORTED)

    @staticmethod
    def ack(msg, reply: Reply):
        """The COMMAND_ACK for ``msg``, addressed to whoever asked."""
        return m.MAVLink_command_ack_message(msg.command, reply.result, 0, 0, msg.get_srcSystem(), msg.get_srcComponent())
