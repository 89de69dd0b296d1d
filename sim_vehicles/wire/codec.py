"""Frames <-> messages for one MAVLink endpoint, one UDP datagram at a time (sans-IO).

Both ends of the wire use it: the vehicles and the twin's link.

pymavlink's parser is a byte stream: a truncated frame would swallow the start of the next
datagram. On UDP each datagram stands alone, so the parser state is reset per datagram and
whatever is left over is counted as truncated.
"""

from __future__ import annotations

import functools
import struct
from collections import Counter
from dataclasses import dataclass, field

from .dialect import mavlink
from .frame_decode import crc16 as _crc16
from .frame_decode import decode_frame
from .signing import Signing
from .upstream_ids import UPSTREAM

_V1 = mavlink.PROTOCOL_MARKER_V1


@dataclass
class RejectCounts:
    """Frames dropped by reason. ``total`` is what a fuzz test checks against."""

    by_reason: Counter = field(default_factory=Counter)

    def add(self, reason: str, n: int = 1) -> None:
        self.by_reason[reason] += n

    @property
    def total(self) -> int:
        return sum(self.by_reason.values())


def _reason(bad: mavlink.MAVLink_bad_data) -> str:
    text = str(bad.reason).lower()
    if "crc" in text:
        return "bad_crc"
    if "prefix" in text:
        return "garbage"
    if "signature" in text:
        return "bad_signature"
    if "incompat" in text:
        return "bad_flags"
    return "malformed"


class FrameCodec:
    """Decodes datagrams into accepted messages and packs outgoing MAVLink 2 messages.

    MAVLink 1 frames are taken as ArduPilot takes them (its channels parse both and answer
    in MAVLink 2, so pymavlink's default v1 client, which switches on the first v2 frame it
    hears, gets answers), unless signing is on: a v1 frame cannot be signed, so it is refused.

    ``encode`` stamps this endpoint's system/component id and sequence number, so the
    same sequence of calls always yields the same bytes.
    """

    def __init__(self, sysid: int, compid: int, signing: Signing | None = None, keep_unknown: bool = False) -> None:
        # one pymavlink object per direction: the parser never checks signatures itself
        # (``Signing.check`` does, with reasons), while the packer signs when asked
        self._mav = mavlink.MAVLink(None, srcSystem=sysid, srcComponent=compid)
        self._mav.robust_parsing = True
        self._tx = mavlink.MAVLink(None, srcSystem=sysid, srcComponent=compid)
        self.signing = signing
        if signing is not None:
            self._tx.signing.secret_key = signing.key
            self._tx.signing.link_id = signing.link_id
            self._tx.signing.sign_outgoing = True
        self.rejects = RejectCounts()
        self.keep_unknown = keep_unknown
        """Pass frames of ids the dialect lacks on (as ``MAVLink_unknown``) instead of dropping
        them: the twin counts them as received, so their sequence numbers are no "loss"."""
        self.frames_in = 0
        self.frames_in_v1 = 0
        self.unknown_in = 0
        self.frames_out = 0
        self.bytes_in = 0
        self.bytes_out = 0

    def decode(self, datagram: bytes, stream: bool = False) -> list[mavlink.MAVLink_message]:
        """Messages in one datagram. ``stream=True`` (TCP, serial) keeps a partial frame
        for the next call instead of counting it as truncated."""
        mav = self._mav
        if not stream:
            mav.buf = bytearray()
            mav.buf_index = 0
            mav.expected_length = mavlink.HEADER_LEN_V1 + 2
            mav.have_prefix_error = False
        self.bytes_in += len(datagram)
        parsed = None if stream else self._clean(datagram)
        if parsed is None:
            try:
                parsed = mav.parse_buffer(datagram) or []
            except Exception:  # pymavlink raises odd types on pathological input
                self.rejects.add("malformed")
                return []
            if mav.buf_len() > 0 and not stream:
                self.rejects.add("truncated")
        out = []
        for msg in parsed:
            if isinstance(msg, mavlink.MAVLink_bad_data):
                self.rejects.add(_reason(msg))
            elif isinstance(msg, mavlink.MAVLink_unknown) and not self.keep_unknown:
                self.rejects.add("unknown_msgid")
            elif isinstance(msg, mavlink.MAVLink_unknown) and not _unknown_checked(msg):
                self.rejects.add("bad_crc")
            elif msg.get_msgbuf()[0] == _V1 and self.signing is not None:
                self.rejects.add("mavlink1")  # as ArduPilot: with signing on, what cannot be signed is refused
            elif self.signing is not None and (why := self.signing.check(msg.get_msgbuf(), (msg.get_srcSystem(), msg.get_srcComponent()))):
                self.rejects.add(why)
            else:
                self.frames_in += 1
                self.frames_in_v1 += msg.get_msgbuf()[0] == _V1  # taken, as ArduPilot does; answered in v2
                self.unknown_in += msg.get_type().startswith("UNKNOWN_")
                out.append(msg)
        return out

    def _clean(self, datagram: bytes) -> list[mavlink.MAVLink_message] | None:
        """The messages of a datagram of whole, unsigned, known MAVLink 2 frames with good CRCs,
        the usual case, decoded frame by frame without pymavlink's byte-stream parser; None for
        anything else, which the parser then takes, with its reasons."""
        frames, i, n = [], 0, len(datagram)
        while i < n:
            if n - i < 12 or datagram[i] != mavlink.PROTOCOL_MARKER_V2 or datagram[i + 2]:
                return None
            end = i + 12 + datagram[i + 1]
            if end > n:
                return None
            frames.append(datagram[i:end])
            i = end
        msgs = [decode_frame(f) for f in frames]
        return None if any(msg is None for msg in msgs) else msgs

    def encode(self, msg: mavlink.MAVLink_message) -> bytes:
        tx = self._tx
        if self.signing is not None:  # pymavlink signs
            tx.signing.timestamp = max(tx.signing.timestamp, self.signing.now())
            buf = msg.pack(tx)
        else:
            # The message's own pack() lays out its payload; the framing is done here, in
            # one CRC call: pymavlink's framing was a third of a simulated vehicle's time.
            # (get_msgId, not msg.id: STATUSTEXT has a field of that name.)
            msg._pack = functools.partial(_frame, msg.get_msgId())
            try:
                buf = msg.pack(tx)
            finally:
                del msg._pack
        tx.seq = (tx.seq + 1) % 256
        self.frames_out += 1
        self.bytes_out += len(buf)
        return buf


def _unknown_checked(msg) -> bool:
    """Give a frame of an id the dialect lacks the header pymavlink leaves off (sequence and
    source, which loss counting needs), and check its CRC where upstream MAVLink names the id
    (``upstream_ids``); an id nobody defines cannot be checked, and is taken on its header."""
    buf = bytes(msg.get_msgbuf())
    v2 = buf[0] == mavlink.PROTOCOL_MARKER_V2
    if v2:
        msg_id, (incompat, compat, seq, sysid, compid) = buf[7] | buf[8] << 8 | buf[9] << 16, buf[2:7]
    else:
        msg_id, incompat, compat, (seq, sysid, compid) = buf[5], 0, 0, buf[2:5]
    msg._header = mavlink.MAVLink_header(msg_id, incompat, compat, buf[1], seq, sysid, compid)
    msg._signed = bool(incompat & 1)
    msg.msg_id = msg_id
    known = UPSTREAM.get(msg_id)
    if known is None:
        return True
    end = len(buf) - (13 if msg._signed else 0)
    return _crc16(buf[1:end - 2] + bytes((known[1],))) == (buf[end - 2] | buf[end - 1] << 8)


def _frame(msg_id: int, mav: mavlink.MAVLink, crc_extra: int, payload: bytes, force_mavlink1: bool = False) -> bytes:
    """An unsigned MAVLink 2 frame, byte for byte what pymavlink packs."""
    payload = payload.rstrip(b"\0") or payload[:1]  # MAVLink 2 drops trailing zeros, keeps one byte
    body = _HEADER.pack(mavlink.PROTOCOL_MARKER_V2, len(payload), 0, 0, mav.seq, mav.srcSystem, mav.srcComponent,
                        msg_id & 0xFFFF, msg_id >> 16) + payload
    return body + _CRC.pack(_crc16(body[1:] + bytes((crc_extra,))))


_HEADER = struct.Struct("<BBBBBBBHB")
_CRC = struct.Struct("<H")

MAX_DATAGRAM = 1200  # below common path MTUs, as ArduPilot's UDP packets are


def coalesce(frames: list[bytes], limit: int = MAX_DATAGRAM) -> list[bytes]:
    """Pack consecutive frames into datagrams of at most ``limit`` bytes (a frame larger
    than that travels alone). Fewer datagrams, same bytes, same order."""
    out: list[bytes] = []
    cur: list[bytes] = []
    size = 0
    for f in frames:
        if cur and size + len(f) > limit:
            out.append(b"".join(cur))
            cur, size = [], 0
        cur.append(f)
        size += len(f)
    if cur:
        out.append(b"".join(cur))
    return out
