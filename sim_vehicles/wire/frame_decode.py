"""One whole, unsigned MAVLink 2 frame -> pymavlink's own message object, in fewer steps.

The same object ``MAVLink.decode`` builds (class, fields, ``_msgbuf``, ``_payload``,
``_crc``, header), checked field by field in ``tests/test_codec.py``. Why: decoding was a
tenth of each side's time in a lockstep slot, and most of pymavlink's steps there re-derive
per message type what never changes (the field order, whether it has arrays) or copy the
frame to slice it. Anything else (a bad CRC, an unknown id, a signed frame) returns None and
goes to pymavlink's parser, which says why.
"""

from __future__ import annotations

from .dialect import mavlink

_HEADER = mavlink.MAVLink_header
_MAP = mavlink.mavlink_map
# CRC-16/MCRF4XX: fastcrc's where pymavlink found it, else pymavlink's own (both framings use it)
crc16 = (lambda b: mavlink.mcrf4xx(b, 0xFFFF)) if getattr(mavlink, "mcrf4xx", None) else (lambda b: mavlink.x25crc(b).crc)


class _Plan:
    """What decoding one message type needs, worked out once."""

    __slots__ = ("cls", "crc_extra", "size", "unpack", "order", "strings", "arrays")

    def __init__(self, cls) -> None:
        self.cls = cls
        self.crc_extra = bytes((cls.crc_extra,))
        self.size = cls.unpacker.size
        self.unpack = cls.unpacker.unpack
        self.arrays = sum(cls.lengths) != len(cls.lengths)
        self.order = tuple(cls.orders)
        self.strings: tuple[int, ...] | None = None  # positions of char[] fields, found on first use


_plans: dict[int, _Plan] = {}


def _fields(plan: _Plan, t: tuple) -> list:
    if not plan.arrays:
        out = [t[i] for i in plan.order]
    else:  # pymavlink's own grouping of array elements
        lengths, out = plan.cls.lengths, []
        for order in plan.order:
            n, tip = lengths[order], sum(lengths[:order])
            out.append(t[tip] if n == 1 or isinstance(t[tip], bytes) else list(t[tip:tip + n]))
    if plan.strings is None:
        plan.strings = tuple(i for i, v in enumerate(out) if isinstance(v, bytes))
    for i in plan.strings:
        out[i] = out[i].rstrip(b"\x00")
    return out


def decode_frame(frame: bytes) -> mavlink.MAVLink_message | None:
    """``frame``: exactly one MAVLink 2 frame with no signature (the caller checked the
    marker, the flags and the length). None where pymavlink's parser must judge it."""
    msg_id = frame[7] | frame[8] << 8 | frame[9] << 16
    plan = _plans.get(msg_id)
    if plan is None:
        cls = _MAP.get(msg_id)
        if cls is None:
            return None
        plan = _plans[msg_id] = _Plan(cls)
    crc = frame[-2] | frame[-1] << 8
    if crc16(frame[1:-2] + plan.crc_extra) != crc:
        return None
    payload = frame[10:-2]
    if len(payload) != plan.size:  # MAVLink 2 trims trailing zeros; extensions beyond are dropped
        payload = payload[:plan.size] if len(payload) > plan.size else payload + bytes(plan.size - len(payload))
    try:
        msg = plan.cls(*_fields(plan, plan.unpack(payload)))
    except Exception:
        return None
    buf = bytearray(frame)
    msg._signed = False
    msg._msgbuf = buf
    msg._payload = buf[6:-2]
    msg._crc = crc
    msg._header = _HEADER(msg_id, frame[2], frame[3], frame[1], frame[4], frame[5], frame[6])
    return msg
