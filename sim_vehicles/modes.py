"""Flight-mode tables for the two autopilot flavours a vehicle can impersonate.

A mode's ``behaviour`` is what the simulator does in it; the encoding is what the wire
carries (ArduCopter's custom-mode numbers, or PX4's main/sub mode packed into 32 bits).
"""

from __future__ import annotations

from dataclasses import dataclass

from .wire.dialect import CopterMode as C
from .wire.dialect import Px4Mode as P
from .wire.dialect import mavlink, px4_mode

HOLD, GUIDED, RTL, LAND, TAKEOFF = "hold", "guided", "rtl", "land", "takeoff"


@dataclass(frozen=True, slots=True)
class Mode:
    name: str
    custom_mode: int
    behaviour: str
    armable: bool = True


@dataclass(frozen=True)
class Flavour:
    name: str
    autopilot: int
    modes: tuple[Mode, ...]
    boot: str
    guided: str
    land: str
    rtl: str
    hold: str
    takeoff: str | None
    """Mode entered by NAV_TAKEOFF, or None where takeoff runs inside the guided mode."""

    def by_name(self, name: str) -> Mode:
        return next(m for m in self.modes if m.name == name)

    def by_custom(self, custom_mode: int) -> Mode | None:
        return next((m for m in self.modes if m.custom_mode == custom_mode), None)

    def custom_from_command(self, p2: float, p3: float) -> int:
        """DO_SET_MODE carries the custom mode in param2 (ArduPilot) or main/sub in 2/3 (PX4)."""
        if self.autopilot == mavlink.MAV_AUTOPILOT_PX4:
            return px4_mode(int(p2), int(p3))
        return int(p2)


ARDUPILOT = Flavour(
    name="ardupilot",
    autopilot=mavlink.MAV_AUTOPILOT_ARDUPILOTMEGA,
    modes=(
        Mode("STABILIZE", C.STABILIZE, HOLD),
        Mode("ALT_HOLD", C.ALT_HOLD, HOLD),
        Mode("GUIDED", C.GUIDED, GUIDED),
        Mode("LOITER", C.LOITER, HOLD),
        Mode("RTL", C.RTL, RTL, armable=False),
        Mode("LAND", C.LAND, LAND, armable=False),
        Mode("POSHOLD", C.POSHOLD, HOLD),
        Mode("BRAKE", C.BRAKE, HOLD),
    ),
    boot="STABILIZE",
    guided="GUIDED",
    land="LAND",
    rtl="RTL",
    hold="LOITER",
    takeoff=None,
)

PX4 = Flavour(
    name="px4",
    autopilot=mavlink.MAV_AUTOPILOT_PX4,
    modes=(
        Mode("MANUAL", P.MANUAL, HOLD),
        Mode("ALTCTL", P.ALTCTL, HOLD),
        Mode("POSCTL", P.POSCTL, HOLD),
        Mode("AUTO.READY", P.AUTO_READY, HOLD),
        Mode("AUTO.TAKEOFF", P.AUTO_TAKEOFF, TAKEOFF),
        Mode("AUTO.LOITER", P.AUTO_LOITER, HOLD),
        Mode("AUTO.RTL", P.AUTO_RTL, RTL),
        Mode("AUTO.LAND", P.AUTO_LAND, LAND),
        Mode("OFFBOARD", P.OFFBOARD, GUIDED),
        Mode("STABILIZED", P.STABILIZED, HOLD),
    ),
    boot="AUTO.LOITER",
    guided="OFFBOARD",
    land="AUTO.LAND",
    rtl="AUTO.RTL",
    hold="AUTO.LOITER",
    takeoff="AUTO.TAKEOFF",
)

FLAVOURS = {f.name: f for f in (ARDUPILOT, PX4)}
