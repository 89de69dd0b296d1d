"""The simulated ground crew: a vehicle that flew, landed and disarmed gets a new pack after
``SIM_BATT_SWAP_S`` seconds on the ground (0: never), as a crew at the pad would swap it.
So a twin that lands a vehicle for a new pack gets one from any fleet of the simulator, its
own or one a user launched, and never has to command a battery reset (which a real aircraft
would take as a full pack that is not there). Pure state; the vehicle asks it each event."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass
class GroundCrew:
    flown: bool = False
    """Airborne since the last pack went in: only a flown pack is swapped (never at boot)."""
    down_since_us: int | None = None
    """Disarmed on the ground since then (None: armed, or not flown)."""

    def watch(self, swap_s: float, armed: bool, airborne: bool, now_us: int) -> bool:
        """True when the crew swaps now; call after every step of the flight."""
        if airborne:
            self.flown = True
        if armed or airborne or not self.flown or swap_s <= 0:
            self.down_since_us = None
            return False
        if self.down_since_us is None:
            self.down_since_us = now_us
        if now_us - self.down_since_us >= swap_s * 1e6:
            self.flown, self.down_since_us = False, None
            return True
        return False

    def next_us(self, swap_s: float) -> float:
        """When the swap falls due (inf: not waiting for one)."""
        if self.down_since_us is None or swap_s <= 0:
            return float("inf")
        return self.down_since_us + swap_s * 1e6
