"""A ground-station session's phases, and what a taken vehicle is never sent (``session.py``)."""

from __future__ import annotations

from enum import Enum

from sim_vehicles.wire.dialect import mavlink as m


class Phase(Enum):
    HEARTBEAT = "waiting for heartbeat"
    STREAMS = "requesting streams"
    FENCE = "setting the fence"
    MODE = "switching to the guided mode"
    ARM = "arming"
    TAKEOFF = "taking off"
    CLIMB = "climbing"
    READY = "ready"
    TAKEN = "taken"
    """Out of the guided mode by someone else's hand (a pilot, another station, a failsafe):
    sent no set-point and no command that steers, until it is back in the guided mode or
    handed back (``hand_back``)."""
    LANDING = "landing for a new pack"
    """Landed by the twin itself (``land_for_pack``): its LAND mode is no one's take; on the
    ground it waits for a swap, then ``relaunch`` brings it up again."""
    FAILED = "failed"


STEERING = frozenset({m.MAV_CMD_DO_SET_MODE, m.MAV_CMD_COMPONENT_ARM_DISARM, m.MAV_CMD_NAV_TAKEOFF, m.MAV_CMD_NAV_LAND,
                      m.MAV_CMD_NAV_RETURN_TO_LAUNCH, m.MAV_CMD_DO_REPOSITION})
"""Commands that move or mode a vehicle: never sent to one that is taken."""
TAKEN_TEXT_S = 10.0
"""A vehicle's warning this recent may say who took it (a failsafe's name); an older one is not named."""
