"""Flight-mode tables for the two autopilot flavours a vehicle can impersonate.

A mode's ``behaviour`` is what the simulator does in it; the encoding is what the wire
carries (ArduCopter's custom-mode numbers, or PX4's main/sub mode packed into 32 bits).
"""

from __future__ import annotations

from dataclasses import dataclass

from .mav import mavlink

HOLD, GUIDED, RTL, LAND, TAKEOFF = "hold", "guided", "rtl", "land", "takeoff"


@dataclass(frozen=True, slots=True)
class Mode:
    name: str
    custom_mode: int
    behaviour: str
    armable: bool = True


def _px4(main: int, sub: int = 0) -> int:
    return (main << 16) | (sub << 24)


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
            return _px4(int(p2), int(p3))
        return int(p2)


ARDUPILOT = Flavour(
    name="ardupilot",
    autopilot=mavlink.MAV_AUTOPILOT_ARDUPILOTMEGA,
    modes=(
        Mode("STABILIZE", 0, HOLD),
        Mode("ALT_HOLD", 2, HOLD),
        Mode("GUIDED", 4, GUIDED),
        Mode("LOITER", 5, HOLD),
        Mode("RTL", 6, RTL, armable=False),
        Mode("LAND", 9, LAND, armable=False),
        Mode("POSHOLD", 16, HOLD),
        Mode("BRAKE", 17, HOLD),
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
        Mode("MANUAL", _px4(1), HOLD),
        Mode("ALTCTL", _px4(2), HOLD),
        Mode("POSCTL", _px4(3), HOLD),
        Mode("AUTO.READY", _px4(4, 1), HOLD),
        Mode("AUTO.TAKEOFF", _px4(4, 2), TAKEOFF),
        Mode("AUTO.LOITER", _px4(4, 3), HOLD),
        Mode("AUTO.RTL", _px4(4, 5), RTL),
        Mode("AUTO.LAND", _px4(4, 6), LAND),
        Mode("OFFBOARD", _px4(6), GUIDED),
        Mode("STABILIZED", _px4(7), HOLD),
    ),
    boot="AUTO.LOITER",
    guided="OFFBOARD",
    land="AUTO.LAND",
    rtl="AUTO.RTL",
    hold="AUTO.LOITER",
    takeoff="AUTO.TAKEOFF",
)

FLAVOURS = {f.name: f for f in (ARDUPILOT, PX4)}
