"""Generators of hostile MAVLink input (for the fuzz tests and scripts/fuzz.py): random
well-formed messages of every dialect type, and byte-level mutations of valid frames."""

from __future__ import annotations

import math
import random

from sim_vehicles.wire.codec import FrameCodec
from sim_vehicles.wire.dialect import mavlink as m

MSG_CLASSES = sorted(m.mavlink_map.values(), key=lambda c: c.id)
_INT_RANGES = {
    "int8_t": (-128, 127), "uint8_t": (0, 255), "int16_t": (-32768, 32767), "uint16_t": (0, 65535),
    "int32_t": (-(2**31), 2**31 - 1), "uint32_t": (0, 2**32 - 1),
    "int64_t": (-(2**63), 2**63 - 1), "uint64_t": (0, 2**64 - 1), "uint8_t_mavlink_version": (0, 255),
}
_FLOATS = (math.nan, math.inf, -math.inf, 0.0, -1.0, 1e30, -1e30, 1e-30)


def _value(rng: random.Random, ftype: str):
    if ftype in ("float", "double"):
        return rng.choice(_FLOATS) if rng.random() < 0.5 else rng.uniform(-1e4, 1e4)
    if ftype == "char":
        return bytes(rng.randrange(32, 127) for _ in range(rng.randrange(0, 16)))
    lo, hi = _INT_RANGES[ftype]
    return rng.choice((lo, hi, 0, 1)) if rng.random() < 0.3 else rng.randint(lo, hi)


def random_message(rng: random.Random, target_system: int | None = None) -> m.MAVLink_message:
    """A message of a random type with random (often pathological) field values."""
    cls = rng.choice(MSG_CLASSES)
    args = []
    for name, ftype, alen in zip(cls.fieldnames, cls.fieldtypes, cls.array_lengths):
        if name == "target_system" and target_system is not None:
            args.append(target_system)
        elif name == "target_component" and target_system is not None:
            args.append(rng.choice((0, 1)))
        elif alen and ftype != "char":
            args.append([_value(rng, ftype) for _ in range(alen)])
        elif alen and ftype == "char":
            args.append(bytes(rng.randrange(0, 256) for _ in range(rng.randrange(0, alen + 1))))
        else:
            args.append(_value(rng, ftype))
    return cls(*args)


def random_frames(rng: random.Random, n: int, target_system: int | None, codec: FrameCodec | None = None):
    """``n`` encoded well-formed frames (those pymavlink can pack)."""
    codec = codec or FrameCodec(rng.randrange(1, 255), rng.randrange(0, 255))
    out = []
    while len(out) < n:
        try:
            out.append(codec.encode(random_message(rng, target_system)))
        except Exception:
            continue  # a value pymavlink refuses to pack is not a frame
    return out


def mutate(rng: random.Random, frame: bytes) -> bytes:
    """Bit flips, truncation, splicing, duplication or oversizing of a valid frame."""
    kind = rng.randrange(6)
    b = bytearray(frame)
    if kind == 0:
        for _ in range(rng.randrange(1, 4)):
            i = rng.randrange(len(b))
            b[i] ^= 1 << rng.randrange(8)
        return bytes(b)
    if kind == 1:
        return bytes(b[: rng.randrange(1, len(b))])
    if kind == 2:
        return bytes(b) + rng.randbytes(rng.randrange(1, 64))
    if kind == 3:
        return bytes(b[: len(b) // 2]) + bytes(b)
    if kind == 4:
        return rng.randbytes(rng.randrange(1, 2000))
    b[1] = rng.randrange(256)  # lie about the payload length
    return bytes(b)


def rate_report_frames(rng: random.Random, n: int, sysid: int, n_users: int) -> list[bytes]:
    """``n`` rate-report chunks from ``sysid``'s payload component that parse as reports
    (name, format; or TUNNEL of the compact type) but carry hostile contents: NaN, infinities, negative rates, a wrong user
    count, indices off the chunk grid or out of range, stamps from any time."""
    from sim_vehicles.wire import compact_report as cr
    from sim_vehicles.wire import rate_report as rr

    codec = FrameCodec(sysid, rr.RATE_COMPID)
    out = []
    for _ in range(n):
        if rng.random() < 0.5:  # the compact format: a header of any values, any length, any levels
            raw = list(rng.randbytes(cr.PAYLOAD_MAX))
            raw[4:6] = list(int(n_users).to_bytes(2, "little")) if rng.random() < 0.5 else raw[4:6]
            out.append(codec.encode(m.MAVLink_tunnel_message(0, 0, cr.PAYLOAD_TYPE, rng.randrange(256), raw)))
            continue
        data = [_value(rng, "float") for _ in range(rr.SLOTS)]
        if rng.random() < 0.5:  # a plausible header, so the checks of the rates themselves are reached
            data[0], data[1] = float(n_users), float(rr.PER_CHUNK * rng.randrange(-1, n_users // rr.PER_CHUNK + 2))
        t = rng.choice((0, 2**63, rng.randrange(0, 2**40)))
        out.append(codec.encode(m.MAVLink_debug_float_array_message(t, rr.NAME, rr.FORMAT, data)))
    return out
