"""A ground-station session's phases, and what a taken vehicle is never sent (``session.py``)."""

from __future__ import annotations

from enum import Enum

from mavtwin.link.autopilots import mode_name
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


def status_line(sess) -> str:
    """A session's phase in words, with its guided mode named, and the streams still missing."""
    from sim_vehicles.wire.rate_report import RATE_COMPID

    if sess.phase is Phase.MODE:
        return f"switching to {sess.control.guided_name}"
    if sess.phase is Phase.TAKEN:
        return (f"taken: in {sess.taken_by}; sent nothing that steers until it is back in {sess.control.guided_name} "
                "or handed back")
    if sess.phase is Phase.STREAMS:
        missing = [m.mavlink_map[i].msgname for i, _ in sess._streams if m.mavlink_map[i].msgname not in sess.mirror.seen]
        report = m.mavlink_map[sess.cfg.report_msg].msgname
        if sess.cfg.report_users and report in missing:
            missing[missing.index(report)] = (
                f"rate reports ({report} from component {RATE_COMPID}: does the vehicle measure a world? "
                "sim-vehicles --world SCENARIO, or the radio-world process beside SITL)")
        return f"{sess.phase.value}, none yet of {', '.join(missing)}" if missing else sess.phase.value
    return sess.phase.value


def who_took(control, mirror, now: float) -> str:
    """Who took a vehicle, as far as it says: the mode it is in, and its last text if recent."""
    recent = mirror.last_text and now - mirror.last_text_at <= TAKEN_TEXT_S
    return mode_name(control, mirror.mode) + (f", last text {mirror.last_text!r}" if recent else "")
