"""A pilot's flight-mode switch, read as ArduCopter reads it: the channel ``FLTMODE_CH`` of RC
input, here RC_CHANNELS_OVERRIDE from any station on the vehicle's links (the simulator has
no radio, so the override stands in for the pilot's transmitter). Pure state, no I/O.

ArduCopter's rules, kept: a pulse maps to one of six positions by its PWM bands (below 1231,
1361, 1491, 1621, 1750, and the rest); a pulse at or below 900 µs or at or above 2200 µs is no
pulse and is ignored; a new position counts once it has held for 200 ms (the switch's
debounce), and only a change of position changes the mode, so a ground station may still
change the mode while the switch is held. An override holds its channel for
``RC_OVERRIDE_TIME`` from its last refresh; 0 on the channel releases it, 65535 leaves it as
it is (MAVLink's "ignore"). With no radio behind a released channel the switch keeps its last
position and the mode stays.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

BANDS_US = (1231, 1361, 1491, 1621, 1750)
"""The first pulse width of positions 2 … 6."""
DEBOUNCE_US = 200_000
RELEASE, IGNORE = 0, 65535


def position(pwm: int) -> int | None:
    """The switch position (1 … 6) of a pulse, or None for no pulse."""
    if not 900 < pwm < 2200:
        return None
    return 1 + sum(pwm >= b for b in BANDS_US)


@dataclass
class ModeSwitch:
    current: int | None = None
    """The position the mode last followed (None: never read)."""
    held: int | None = None
    """The position the channel shows now, and since when (``since_us``)."""
    since_us: int = 0
    expires_us: float = -math.inf

    def override(self, pwm: int, now_us: int, hold_s: float) -> None:
        """One RC_CHANNELS_OVERRIDE value for the mode channel."""
        if pwm == IGNORE:
            return
        if pwm == RELEASE:
            self.held, self.expires_us = None, -math.inf
            return
        pos = position(pwm)
        if pos is None:
            return
        if pos != self.held:
            self.held, self.since_us = pos, now_us
        self.expires_us = now_us + hold_s * 1e6

    def due(self, now_us: int) -> int | None:
        """The position to switch the mode to now, once (None: no change)."""
        if self.held is not None and now_us >= self.expires_us:
            self.held = None  # the override lapsed: nothing holds the channel
        if self.held is None or self.held == self.current or now_us - self.since_us < DEBOUNCE_US:
            return None
        self.current = self.held
        return self.current

    def next_event_us(self) -> float:
        """When ``due`` may next change something, absent new input."""
        if self.held is None:
            return math.inf
        if self.held != self.current:
            return min(self.since_us + DEBOUNCE_US, self.expires_us)
        return self.expires_us
