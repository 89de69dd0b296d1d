"""The compact rate report: the same measurement as ``rate_report``'s DEBUG_FLOAT_ARRAY, sized
for a telemetry radio. Pure functions, no IO.

Container: common TUNNEL (id 385), from the payload component (``RATE_COMPID``) to the
station that asked for it, ``payload_type`` = ``PAYLOAD_TYPE``. TUNNEL's definition keeps
types above 32767 for local use, so any MAVLink stack forwards, logs and decodes the frame,
and this layout is what a decoder needs on top. Little-endian, one chunk per frame:

====== ==== ===========================================================================
offset size field
====== ==== ===========================================================================
0      4    time_boot_ms: the LOCAL_POSITION_NED sample the report rides with
4      2    N, the number of users
6      2    the first user in this chunk
8      2    lo: float16, bit/s/Hz
10     2    step: float16, bit/s/Hz per level
12     1    bits per rate: 4 or 8
13     ...  the chunk's levels q, packed low nibble first where bits = 4
====== ==== ===========================================================================

A rate is ``lo + q * step``. The encoder takes ``lo`` at or below the report's smallest rate
and ``step`` so that the largest is ``2**bits - 1`` levels up, both as float16 values, and
rounds each rate to its nearest level: the error it adds is at most ``step / 2`` per rate,
``(max - min) / (2 * (2**bits - 1))`` to within float16's rounding of the step (2^-11 of it).
At 4 bits and 100 users one chunk is 63 B of payload, a 81 B frame once MAVLink 2 trims the
unused tail: about a sixth of the float report's two frames (482 B).
"""

from __future__ import annotations

import math
import struct

import numpy as np

from .dialect import mavlink as m

REPORT = m.MAVLINK_MSG_ID_TUNNEL
PAYLOAD_TYPE = 42_929
"""TUNNEL payload_type of a compact rate report (a local type: above 32767)."""
HEADER = struct.Struct("<IHHeeB")
PAYLOAD_MAX = 128
BITS = (4, 8)
F16_MAX = float(np.finfo(np.float16).max)


def per_chunk(bits: int) -> int:
    """Rates in one TUNNEL frame at ``bits`` per rate."""
    return (PAYLOAD_MAX - HEADER.size) * 8 // bits


def quantize(rates, bits: int) -> tuple[float, float, np.ndarray]:
    """(lo, step, levels) of ``rates`` at ``bits`` per rate; lo and step are float16 values."""
    if bits not in BITS:
        raise ValueError(f"a compact report has {BITS} bits per rate, got {bits}")
    r = np.asarray(rates, dtype=float)
    rmin, rmax = (float(r.min()), float(r.max())) if r.size else (math.nan, math.nan)  # a NaN or inf shows in one of them
    if not (math.isfinite(rmin) and math.isfinite(rmax)) or rmin < 0 or rmax > F16_MAX:
        raise ValueError(f"a compact report holds finite rates in [0, {F16_MAX:g}] bit/s/Hz")
    top = (1 << bits) - 1
    lo = np.float16(rmin)
    if float(lo) > rmin:
        lo = np.nextafter(lo, np.float16(-1))
    span = rmax - float(lo)
    step = np.float16(span / top)
    if float(step) * top < span:
        step = np.nextafter(step, np.float16(np.inf))
    q = np.zeros(r.shape, dtype=np.uint8) if step == 0 else np.clip(np.rint((r - float(lo)) / float(step)), 0, top).astype(np.uint8)
    return float(lo), float(step), q


def error_bound(rates, bits: int) -> float:
    """The largest error that quantizing ``rates`` at ``bits`` adds to any one of them."""
    return quantize(rates, bits)[1] / 2


def _pack(q: np.ndarray, bits: int) -> bytes:
    if bits == 8:
        return q.tobytes()
    q = np.append(q, 0) if len(q) % 2 else q
    return (q[0::2] | (q[1::2] << 4)).astype(np.uint8).tobytes()


def _unpack(raw: bytes, bits: int, count: int) -> np.ndarray:
    b = np.frombuffer(raw, dtype=np.uint8)
    if bits == 8:
        return b[:count]
    return np.column_stack([b & 0x0F, b >> 4]).reshape(-1)[:count]


def encode(time_ms: int, rates, bits: int = 4, target: tuple[int, int] = (0, 0)) -> list[m.MAVLink_tunnel_message]:
    """One report as its TUNNEL frames, addressed to ``target`` (system, component)."""
    r = np.asarray(rates, dtype=float)
    n = len(r)
    if not 0 < n < 1 << 16:
        raise ValueError(f"a compact report holds 1 to 65535 users, got {n}")
    step_n = per_chunk(bits)
    out = []
    for first in range(0, n, step_n):
        part = r[first:first + step_n]
        lo, step, q = quantize(part, bits)
        payload = HEADER.pack(int(time_ms) & 0xFFFFFFFF, n, first, lo, step, bits) + _pack(q, bits)
        out.append(m.MAVLink_tunnel_message(target[0], target[1], PAYLOAD_TYPE, len(payload),
                                            list(payload) + [0] * (PAYLOAD_MAX - len(payload))))
    return out


def is_compact(msg) -> bool:
    return msg.get_msgId() == REPORT and msg.payload_type == PAYLOAD_TYPE


def claimed_users(msg) -> int:
    """N as a chunk's header gives it (0 for a payload shorter than the header)."""
    if not HEADER.size <= msg.payload_length <= PAYLOAD_MAX:
        return 0
    return HEADER.unpack_from(bytes(msg.payload[:HEADER.size]))[1]


def decode(msg) -> tuple[int, int, int, list[float]]:
    """(time_ms, N, first user, rates) of one frame; ``ValueError`` with the reason in a few
    words for a frame that is not a whole, sane chunk."""
    length = msg.payload_length
    if not HEADER.size <= length <= PAYLOAD_MAX:
        raise ValueError(f"payload of {length} B: a chunk has a {HEADER.size} B header, at most {PAYLOAD_MAX} B")
    raw = bytes(msg.payload[:length])
    t_ms, n, first, lo, step, bits = HEADER.unpack_from(raw)
    if bits not in BITS:
        raise ValueError(f"{bits} bits per rate (known: {BITS})")
    if not (math.isfinite(lo) and math.isfinite(step)) or lo < 0 or step < 0:
        raise ValueError(f"scale not finite or negative (lo {lo!r}, step {step!r})")
    count = min(per_chunk(bits), n - first) if first < n else 0
    if count <= 0 or first % per_chunk(bits):
        raise ValueError(f"first user {first} of {n}: not on the {per_chunk(bits)}-rate chunk grid")
    need = HEADER.size + -(-count * bits // 8)
    if length != need:
        raise ValueError(f"payload of {length} B where {count} rates at {bits} bits take {need} B")
    q = _unpack(raw[HEADER.size:], bits, count)
    return t_ms, n, first, (lo + q.astype(float) * step).tolist()
