"""Who may fly a vehicle: the ground station that armed it, or a fixed allow-list.

Reading is open to every ground station (streams, parameters, one-shot messages), so a
second GCS can watch; anything that moves the vehicle or changes its settings needs
control. A refused command gets COMMAND_ACK DENIED; a refused set-point or parameter write
is dropped and counted, as they have no ACK.
"""

from __future__ import annotations

from .wire.dialect import mavlink as m

CONTROL_MESSAGES = frozenset({
    m.MAVLINK_MSG_ID_COMMAND_LONG, m.MAVLINK_MSG_ID_COMMAND_INT, m.MAVLINK_MSG_ID_SET_MODE, m.MAVLINK_MSG_ID_PARAM_SET,
    m.MAVLINK_MSG_ID_SET_POSITION_TARGET_LOCAL_NED, m.MAVLINK_MSG_ID_SET_POSITION_TARGET_GLOBAL_INT,
})
READ_ONLY_COMMANDS = frozenset({
    m.MAV_CMD_SET_MESSAGE_INTERVAL, m.MAV_CMD_REQUEST_MESSAGE, m.MAV_CMD_GET_HOME_POSITION,
    m.MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES,
})


def needs_control(msg) -> bool:
    mid = msg.get_msgId()
    if mid not in CONTROL_MESSAGES:
        return False
    return getattr(msg, "command", None) not in READ_ONLY_COMMANDS


def may_control(src: int, owner: int | None, allow: frozenset[int] | None) -> bool:
    """With an allow-list, only its systems; without, whoever armed it (anyone while disarmed)."""
    if allow is not None:
        return src in allow
    return owner is None or src == owner
