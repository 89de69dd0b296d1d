"""Message ids of upstream MAVLink that the ardupilotmega dialect (pymavlink's) lacks.

PX4 builds from upstream MAVLink's common and development sets, which run ahead of ArduPilot's
copy that pymavlink ships; even pymavlink's ``all`` dialect lacks these. PX4 v1.15 SITL sends
EVENT, CURRENT_EVENT_SEQUENCE, LINK_NODE_STATUS and TIME_ESTIMATE_TO_TARGET unasked. The twin
keeps ardupilotmega (it also parses ArduPilot's own messages, which ``common`` lacks) and this
table, so such frames are CRC-checked, named, and counted as received instead of as sequence
gaps. Name and CRC_EXTRA per id, from upstream mavlink at the commit PX4 v1.15 pins
(a3558d6b), as pymavlink's mavparse computes them.
"""

from __future__ import annotations

import struct

from .dialect import mavlink

UPSTREAM: dict[int, tuple[str, int]] = {
    8: ("LINK_NODE_STATUS", 117),
    19: ("PARAM_ACK_TRANSACTION", 137),
    80: ("COMMAND_CANCEL", 14),
    290: ("ESC_INFO", 251),
    291: ("ESC_STATUS", 10),
    298: ("WIFI_NETWORK_INFO", 237),
    300: ("PROTOCOL_VERSION", 217),
    334: ("CELLULAR_STATUS", 72),
    336: ("CELLULAR_CONFIG", 245),
    354: ("SET_VELOCITY_LIMITS", 210),
    355: ("VELOCITY_LIMITS", 6),
    361: ("FIGURE_EIGHT_EXECUTION_STATUS", 93),
    369: ("BATTERY_STATUS_V2", 151),
    380: ("TIME_ESTIMATE_TO_TARGET", 232),
    395: ("COMPONENT_INFORMATION", 0),
    396: ("COMPONENT_INFORMATION_BASIC", 50),
    397: ("COMPONENT_METADATA", 182),
    400: ("PLAY_TUNE_V2", 110),
    401: ("SUPPORTED_TUNES", 183),
    410: ("EVENT", 160),
    411: ("CURRENT_EVENT_SEQUENCE", 106),
    412: ("REQUEST_EVENT", 33),
    413: ("RESPONSE_EVENT_ERROR", 77),
    414: ("GROUP_START", 109),
    415: ("GROUP_END", 161),
    420: ("RADIO_RC_CHANNELS", 20),
    435: ("AVAILABLE_MODES", 134),
    436: ("CURRENT_MODE", 193),
    437: ("AVAILABLE_MODES_MONITOR", 30),
    510: ("TARGET_ABSOLUTE", 245),
    511: ("TARGET_RELATIVE", 28),
}


def name_of(msg_id: int) -> str:
    """The upstream name of an id the dialect lacks, else UNKNOWN_<id> (as pymavlink calls it)."""
    known = UPSTREAM.get(msg_id)
    return known[0] if known else f"UNKNOWN_{msg_id}"


class UpstreamMessage(mavlink.MAVLink_message):
    """A message of one of these ids with its payload already laid out (the px4 flavour sends
    PX4's EVENT and CURRENT_EVENT_SEQUENCE); framed, signed and trimmed like any other."""

    def __init__(self, msg_id: int, payload: bytes) -> None:
        name, self.crc_extra = UPSTREAM[msg_id]
        super().__init__(msg_id, name)
        self._fieldnames = []
        self.payload = payload

    def pack(self, mav, force_mavlink1: bool = False) -> bytes:
        return self._pack(mav, self.crc_extra, self.payload, force_mavlink1=force_mavlink1)


def event(seq: int, time_boot_ms: int, event_id: int, args: bytes = b"") -> UpstreamMessage:
    """EVENT (410): id, its time, the sequence number, broadcast, info level, 40 argument bytes."""
    return UpstreamMessage(410, struct.pack("<IIHBBB", event_id, time_boot_ms, seq, 0, 0, 0x66) + args.ljust(40, b"\0")[:40])


def current_event_sequence(seq: int) -> UpstreamMessage:
    return UpstreamMessage(411, struct.pack("<HB", seq, 0))
