"""Read any standard .tlog: every whole, CRC-valid frame, with the byte ranges it skipped.

A record is an 8-byte big-endian timestamp (µs since the Unix epoch) and one MAVLink 1 or 2
frame. The reader trusts nothing: a frame counts only if its length fits the file and its
checksum (with the message's CRC_EXTRA) is right. After a bad record it resynchronises on
the next position that holds a plausible timestamp and a valid frame, and reports the
skipped bytes by offset. Frames of ids the dialect lacks are checked with upstream MAVLink's
CRC_EXTRA where ``upstream_ids`` names them (PX4's EVENT and the like); ids nobody defines
cannot be checked, so they are skipped and reported too.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from pymavlink.generator.mavcrc import x25crc

from .dialect import mavlink as m
from .errors import BadValue
from .tlog_write import STAMP
from .upstream_ids import UPSTREAM

V1, V2 = 0xFE, 0xFD
SIGNED = 0x01
MIN_T_US, MAX_T_US = 946_684_800_000_000, 4_102_444_800_000_000  # 2000 .. 2100
SNIFF_BYTES = 65536


class TlogError(BadValue):
    """The file is not a telemetry log at all."""


@dataclass(frozen=True, slots=True)
class Frame:
    offset: int
    """Byte offset of the record (its timestamp) in the file."""
    t_us: int
    raw: bytes
    source: int = 0
    """Which file it came from, when several logs are read as one."""

    @property
    def msgid(self) -> int:
        r = self.raw
        return r[5] if r[0] == V1 else r[7] | r[8] << 8 | r[9] << 16

    @property
    def src(self) -> tuple[int, int]:
        r = self.raw
        return (r[3], r[4]) if r[0] == V1 else (r[5], r[6])


@dataclass(frozen=True, slots=True)
class Skipped:
    offset: int
    length: int
    reason: str


@dataclass
class Tlog:
    path: str
    size: int
    frames: list[Frame] = field(default_factory=list)
    skipped: list[Skipped] = field(default_factory=list)


def _frame_len(data: bytes, i: int) -> int:
    """Length of the frame whose magic byte is at ``i`` (it may run past the end)."""
    if data[i] == V1:
        return 8 + data[i + 1] if i + 1 < len(data) else 8
    if i + 2 >= len(data):
        return 12
    return 12 + data[i + 1] + (13 if data[i + 2] & SIGNED else 0)


def _check(data: bytes, i: int, n: int) -> str | None:
    """None if the n-byte frame at i is whole and its CRC is right, else why not."""
    if i + n > len(data):
        return "truncated frame"
    fr = data[i : i + n]
    v1 = fr[0] == V1
    msgid = fr[5] if v1 else fr[7] | fr[8] << 8 | fr[9] << 16
    cls = m.mavlink_map.get(msgid)
    crc_extra = cls.crc_extra if cls is not None else UPSTREAM.get(msgid, (None, None))[1]
    if crc_extra is None:
        return f"unknown message id {msgid}"
    hdr = 6 if v1 else 10
    plen = fr[1]
    crc = x25crc(fr[1 : hdr + plen])
    crc.accumulate(bytes([crc_extra]))
    if crc.crc != fr[hdr + plen] | fr[hdr + plen + 1] << 8:
        return "bad checksum"
    return None


def _record_at(data: bytes, p: int, last_t: int | None) -> tuple[int, str | None]:
    """(frame length, None) if a good record starts at p, else (0, reason)."""
    if p + 9 > len(data):
        return 0, "truncated record"
    t = STAMP.unpack_from(data, p)[0]
    if data[p + 8] not in (V1, V2):
        return 0, "no MAVLink frame after the timestamp"
    if not MIN_T_US <= t <= MAX_T_US or (last_t is not None and abs(t - last_t) > 86_400_000_000):
        return 0, "implausible timestamp"
    n = _frame_len(data, p + 8)
    why = _check(data, p + 8, n)
    return (n, None) if why is None else (0, why)


def _resync(data: bytes, start: int, last_t: int | None) -> int:
    """The next offset >= start where a good record begins, or len(data)."""
    q = start
    while True:
        hits = [h for h in (data.find(bytes([V1]), q + 8), data.find(bytes([V2]), q + 8)) if h >= 0]
        if not hits:
            return len(data)
        p = min(hits) - 8
        if _record_at(data, p, last_t)[1] is None:
            return p
        q = p + 1


def parse(data: bytes, path: str = "<bytes>") -> Tlog:
    log = Tlog(path, len(data))
    p, last_t = 0, None
    while p < len(data):
        n, why = _record_at(data, p, last_t)
        if why is None:
            t = STAMP.unpack_from(data, p)[0]
            log.frames.append(Frame(p, t, bytes(data[p + 8 : p + 8 + n])))
            last_t = t
            p += 8 + n
            continue
        q = _resync(data, p + 1, last_t)
        log.skipped.append(Skipped(p, q - p, why))
        p = q
    return log


def read(path: str | Path) -> Tlog:
    p = Path(path)
    if not p.exists():
        raise TlogError(f"{p}: no such log")
    if p.is_dir():
        raise TlogError(f"{p} is a folder: name a .tlog file")
    data = p.read_bytes()
    # a big file must show a record early; a small one is parsed whole before it is judged
    head = data[:SNIFF_BYTES] if len(data) > SNIFF_BYTES else data
    if len(data) > SNIFF_BYTES and _resync(head, 0, None) >= len(head) and _record_at(data, 0, None)[1] is not None:
        raise _not_a_tlog(p, f"its first {SNIFF_BYTES} bytes")
    log = parse(data, str(p))
    if len(data) >= 9 and not log.frames:
        raise _not_a_tlog(p, f"its {len(data)} bytes")
    return log


def _not_a_tlog(p: Path, where: str) -> TlogError:
    return TlogError(f"{p} is not a telemetry log (.tlog): no MAVLink frame behind an 8-byte timestamp in {where}")


__all__ = ["Frame", "Skipped", "Tlog", "TlogError", "parse", "read"]
