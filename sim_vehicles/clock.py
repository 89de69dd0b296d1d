"""Fleet clocks. Vehicle time is integer µs since the fleet started.

- ``RealTimeClock``: wall time, optionally sped up; held at 0 until first contact, where nobody
  watches the boot (no ``--out``), so the bring-up a ground station sees does not depend on how
  long the fleet waited for it, nor, through that wait, on the speedup.
- ``LockstepClock``: time moves only when the trainer asks. The request travels as MAVLink
  (COMMAND_LONG MAV_CMD_USER_1 to the fleet's simulator component, param1 = dt in ms), so
  it is counted and logged like every other frame; ``parse_advance`` is its sans-IO core.
"""

from __future__ import annotations

import math
import time
from typing import Callable

from .wire.dialect import CMD_LOCKSTEP_ADVANCE, SIM_COMPID, SIM_SYSID
from .wire.dialect import mavlink as m

MAX_ADVANCE_MS = 60_000


class RealTimeClock:
    """``held``: time stays at 0 until ``start`` (the fleet starts it at first contact)."""

    def __init__(self, speedup: float = 1.0, monotonic: Callable[[], float] = time.monotonic, held: bool = False) -> None:
        if not math.isfinite(speedup) or speedup <= 0:
            raise ValueError(f"speedup must be a positive number, got {speedup}")
        self.speedup = speedup
        self._mono = monotonic
        self._t0 = monotonic()
        self.held = held

    def start(self) -> None:
        if self.held:
            self.held = False
            self._t0 = self._mono()

    def now_us(self) -> int:
        return 0 if self.held else int((self._mono() - self._t0) * self.speedup * 1e6)

    def wall_seconds_until(self, t_us: float) -> float:
        return max(0.0, (t_us - self.now_us()) / 1e6 / self.speedup)


class LockstepClock:
    def __init__(self) -> None:
        self._now_us = 0

    def now_us(self) -> int:
        return self._now_us

    def advance(self, dt_us: int) -> int:
        self._now_us += dt_us
        return self._now_us


def parse_advance(msg: m.MAVLink_message) -> tuple[int | None, int]:
    """(dt in µs, MAV_RESULT) for a message sent to the simulator component.

    dt is None when the message is not an advance request at all; param1 must be a finite
    number of milliseconds in [0, 60000] (0 just reports the time).
    """
    if msg.get_type() != "COMMAND_LONG" or msg.command != CMD_LOCKSTEP_ADVANCE:
        return None, m.MAV_RESULT_UNSUPPORTED
    if msg.target_system not in (0, SIM_SYSID) or msg.target_component not in (0, SIM_COMPID):
        return None, m.MAV_RESULT_DENIED
    dt_ms = msg.param1
    if not math.isfinite(dt_ms) or not 0 <= dt_ms <= MAX_ADVANCE_MS:
        return None, m.MAV_RESULT_DENIED
    return int(round(dt_ms * 1000)), m.MAV_RESULT_ACCEPTED
