"""How a parameter's value rides in the float field of PARAM_VALUE and PARAM_SET. ArduPilot
casts (an integer 3 travels as 3.0); PX4 copies an integer's bytes into the float (3 travels
as the float whose bits are 3, about 4.2e-45), and ignores a PARAM_SET whose type is not the
parameter's own (PX4 SITL: no echo, the value kept). Pure functions, shared by the simulator
and the twin."""

from __future__ import annotations

import struct

from .dialect import mavlink as m

_INT = {m.MAV_PARAM_TYPE_INT8: "<i", m.MAV_PARAM_TYPE_INT16: "<i", m.MAV_PARAM_TYPE_INT32: "<i",
        m.MAV_PARAM_TYPE_UINT8: "<I", m.MAV_PARAM_TYPE_UINT16: "<I", m.MAV_PARAM_TYPE_UINT32: "<I"}


def encode(value: float, kind: int, bytewise: bool) -> float:
    """The float that carries ``value`` of type ``kind``."""
    fmt = _INT.get(kind)
    if not bytewise or fmt is None:
        return float(value)
    return struct.unpack("<f", struct.pack(fmt, int(round(value))))[0]


def decode(raw: float, kind: int, bytewise: bool) -> float:
    """The value a float of type ``kind`` carries."""
    fmt = _INT.get(kind)
    if not bytewise or fmt is None:
        return float(raw)
    return float(struct.unpack(fmt, struct.pack("<f", raw))[0])
