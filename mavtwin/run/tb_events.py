"""TensorBoard event files without TensorFlow or tensorboard: scalar summaries only.

A file is a sequence of TFRecords (length, masked CRC32C of the length, payload, masked
CRC32C of the payload) whose payloads are ``Event`` protobufs, encoded here by hand:
Event{wall_time=1 double, step=2 int64, file_version=3 string, summary=5 Summary},
Summary{value=1 repeated Value}, Value{tag=1 string, simple_value=2 float}.
Each write is flushed, so a crash loses nothing already logged.
"""

from __future__ import annotations

import struct
import time
from pathlib import Path


def _crc32c_table() -> list[int]:
    table = []
    for i in range(256):
        c = i
        for _ in range(8):
            c = (c >> 1) ^ 0x82F63B78 if c & 1 else c >> 1
        table.append(c)
    return table


_TABLE = _crc32c_table()


def crc32c(data: bytes) -> int:
    c = 0xFFFFFFFF
    for b in data:
        c = _TABLE[(c ^ b) & 0xFF] ^ (c >> 8)
    return c ^ 0xFFFFFFFF


def _masked(data: bytes) -> bytes:
    c = crc32c(data)
    return struct.pack("<I", (((c >> 15) | (c << 17)) + 0xA282EAD8) & 0xFFFFFFFF)


def _varint(n: int) -> bytes:
    out = bytearray()
    n &= (1 << 64) - 1
    while True:
        b = n & 0x7F
        n >>= 7
        if n:
            out.append(b | 0x80)
        else:
            out.append(b)
            return bytes(out)


def _field(tag: int, payload: bytes) -> bytes:
    return _varint(tag) + _varint(len(payload)) + payload


def _event(wall_time: float, step: int, body: bytes) -> bytes:
    return b"\x09" + struct.pack("<d", wall_time) + b"\x10" + _varint(step) + body


class EventWriter:
    def __init__(self, log_dir: str | Path) -> None:
        d = Path(log_dir)
        d.mkdir(parents=True, exist_ok=True)
        self.path = d / f"events.out.tfevents.{int(time.time())}.mavtwin.{time.monotonic_ns() % 10**9}"
        self._f = self.path.open("ab")
        self._write(_event(time.time(), 0, _field(0x1A, b"brain.Event:2")))

    def _write(self, payload: bytes) -> None:
        header = struct.pack("<Q", len(payload))
        self._f.write(header + _masked(header) + payload + _masked(payload))
        self._f.flush()

    def scalars(self, step: int, values: dict[str, float]) -> None:
        """One event holding several scalars (tag -> value) at ``step``."""
        summary = b"".join(
            _field(0x0A, _field(0x0A, tag.encode()) + b"\x15" + struct.pack("<f", float(v))) for tag, v in values.items()
        )
        self._write(_event(time.time(), step, _field(0x2A, summary)))

    def close(self) -> None:
        self._f.close()
