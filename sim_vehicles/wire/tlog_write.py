"""Write standard telemetry logs (.tlog): each record is an 8-byte big-endian timestamp in
microseconds since the Unix epoch, then one raw MAVLink frame. pymavlink, MAVProxy and
MAVExplorer read them.

Writes go to a buffer that a background thread flushes twice a second, so a crash loses
at most the last second of traffic while a busy link costs no system call per frame.
"""

from __future__ import annotations

import os
import struct
import threading
from pathlib import Path

STAMP = struct.Struct(">Q")
FLUSH_EVERY_S = 0.5


def record(t_us: int, frame: bytes) -> bytes:
    """One tlog record."""
    return STAMP.pack(t_us) + frame


class TlogWriter:
    """``w = TlogWriter(path); w.write(t_us, frame); ...; w.close()``. Thread-safe."""

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._f = open(self.path, "ab")
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self.frames = 0
        self._flusher = threading.Thread(target=self._flush_loop, name=f"tlog-{self.path.name}", daemon=True)
        self._flusher.start()

    def write(self, t_us: int, frame: bytes) -> None:
        with self._lock:
            if not self._f.closed:
                self._f.write(STAMP.pack(t_us))
                self._f.write(frame)
                self.frames += 1

    def flush(self) -> None:
        with self._lock:
            if not self._f.closed:
                self._f.flush()

    def _flush_loop(self) -> None:
        while not self._stop.wait(FLUSH_EVERY_S):
            self.flush()

    def close(self) -> None:
        self._stop.set()
        with self._lock:
            if not self._f.closed:
                self._f.flush()
                os.fsync(self._f.fileno())
                self._f.close()


__all__ = ["TlogWriter", "record", "STAMP"]
