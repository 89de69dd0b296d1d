"""The autopilots' battery failsafes, by their own parameters. Pure state and functions.

- ArduCopter: low when the voltage stays below ``BATT_LOW_VOLT`` for ``BATT_LOW_TIMER``
  seconds, or the remaining charge falls below ``BATT_LOW_MAH``; critical likewise with
  ``BATT_CRT_VOLT`` and ``BATT_CRT_MAH`` (a threshold of 0 is off). Each level, once reached,
  acts once while armed: ``BATT_FS_LOW_ACT`` / ``BATT_FS_CRT_ACT`` (0 none, 1 land, 2 RTL,
  3 SmartRTL or RTL: RTL here, 4 SmartRTL or land: land, 5 terminate: land here, the
  simulator cuts no motors, 6 DO_LAND_START or RTL: RTL).
- PX4: low, critical and emergency at the remaining shares ``BAT_LOW_THR``, ``BAT_CRIT_THR``
  and ``BAT_EMERGEN_THR``; ``COM_LOW_BAT_ACT`` 0 warns, 2 lands at critical, 3 returns at
  critical and lands at emergency.

Levels only rise, until a new pack (``reset``). Each is said as a STATUSTEXT (the
simulator's words, not claimed to be the autopilots' own).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from . import battery as bat
from .params import ParamTable
from .wire.dialect import mavlink as m

LOW, CRITICAL, EMERGENCY = 1, 2, 3
NAMES = {LOW: "low", CRITICAL: "critical", EMERGENCY: "emergency"}
_ARDUPILOT_ACTION = {0: None, 1: "land", 2: "rtl", 3: "rtl", 4: "land", 5: "land", 6: "rtl"}


@dataclass
class BatteryWatch:
    level: int = 0
    low_since_us: int | None = None
    crit_since_us: int | None = None

    def reset(self) -> None:
        self.level, self.low_since_us, self.crit_since_us = 0, None, None


def _since(since: int | None, below: bool, now_us: int) -> int | None:
    return (now_us if since is None else since) if below else None


def level(w: BatteryWatch, p: ParamTable, px4: bool, volts: float, remaining_mah: float, share: float, now_us: int) -> int:
    """The level the pack is at now (and the watch's voltage timers updated)."""
    if px4:
        return max((lv for lv, name in ((LOW, "BAT_LOW_THR"), (CRITICAL, "BAT_CRIT_THR"), (EMERGENCY, "BAT_EMERGEN_THR"))
                    if share <= p[name]), default=0)
    w.low_since_us = _since(w.low_since_us, 0 < p["BATT_LOW_VOLT"] and volts < p["BATT_LOW_VOLT"], now_us)
    w.crit_since_us = _since(w.crit_since_us, 0 < p["BATT_CRT_VOLT"] and volts < p["BATT_CRT_VOLT"], now_us)
    timer = p["BATT_LOW_TIMER"] * 1e6
    crit = (w.crit_since_us is not None and now_us - w.crit_since_us >= timer) or 0 < remaining_mah < p["BATT_CRT_MAH"] \
        or (p["BATT_CRT_MAH"] > 0 and remaining_mah <= 0)
    low = (w.low_since_us is not None and now_us - w.low_since_us >= timer) or 0 < remaining_mah < p["BATT_LOW_MAH"] \
        or (p["BATT_LOW_MAH"] > 0 and remaining_mah <= 0)
    return CRITICAL if crit else LOW if low else 0


def action(p: ParamTable, px4: bool, lv: int) -> str | None:
    """The behaviour reaching level ``lv`` switches to ("rtl", "land"), or None."""
    if px4:
        act = int(p["COM_LOW_BAT_ACT"])
        return {(2, CRITICAL): "land", (2, EMERGENCY): "land", (3, CRITICAL): "rtl", (3, EMERGENCY): "land"}.get((act, lv))
    return _ARDUPILOT_ACTION.get(int(p["BATT_FS_LOW_ACT" if lv == LOW else "BATT_FS_CRT_ACT"]))


def next_us(w: BatteryWatch, p: ParamTable, px4: bool, now_us: int) -> float:
    """When a voltage timer next runs out, absent new input (after ``now_us``)."""
    if px4:
        return math.inf
    timer = p["BATT_LOW_TIMER"] * 1e6
    return min((s + timer for s in (w.low_since_us, w.crit_since_us) if s is not None and s + timer > now_us), default=math.inf)


def text(lv: int, px4: bool, volts: float, used_mah: float) -> str:
    if px4:
        return f"{NAMES[lv].capitalize()} battery level! Battery failsafe"
    return f"Battery 1 is {NAMES[lv]} {volts:.2f}V used {used_mah:.0f} mAh"  # (ArduCopter's form, under 50 bytes)


def watch(v) -> None:
    """The battery failsafe of vehicle ``v``: each level said once, and acted on while flying."""
    bp, b, ap = v.battery_params, v.battery, v.autopilot
    volts = bat.voltage_v(bp, b)
    lv = level(v.battery_watch, v.params, ap.px4, volts, bp.capacity_mah - b.charge_mah, bat.remaining_fraction(bp, b), v.now_us)
    if lv <= v.battery_watch.level:
        return
    v.battery_watch.level = lv
    severity = m.MAV_SEVERITY_CRITICAL if lv >= CRITICAL else m.MAV_SEVERITY_WARNING
    v.statustext(text(lv, ap.px4, volts, b.charge_mah), severity)
    ap.failsafe(action(v.params, ap.px4, lv), v.state)
