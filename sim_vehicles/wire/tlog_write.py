"""Write standard telemetry logs (.tlog): each record is an 8-byte big-endian timestamp in
microseconds since the Unix epoch, then one raw MAVLink frame. pymavlink, MAVProxy and
MAVExplorer read them.

Writes go to a buffer that a background thread flushes twice a second, so a crash loses
at most the last second of traffic while a busy link costs no system call per frame. One
thread flushes every open log: a thread per log (256 for every world on MAVLink) woke 512
times a second and took the interpreter from the thread that flies the vehicles each time.
"""

from __future__ import annotations

import os
import struct
import threading
import time
import weakref
from pathlib import Path

STAMP = struct.Struct(">Q")
FLUSH_EVERY_S = 0.5
_open: weakref.WeakSet[TlogWriter] = weakref.WeakSet()
_flusher_lock = threading.Lock()
_flusher: list[threading.Thread] = []


def _flush_loop() -> None:
    while True:
        time.sleep(FLUSH_EVERY_S)
        with _flusher_lock:
            writers = list(_open)
        for w in writers:
            w.flush()


def _register(w: TlogWriter) -> None:
    with _flusher_lock:
        _open.add(w)
        if not _flusher or not _flusher[0].is_alive():
            _flusher[:] = [threading.Thread(target=_flush_loop, name="tlog-flush", daemon=True)]
            _flusher[0].start()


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
        self.frames = 0
        _register(self)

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

    def close(self) -> None:
        with _flusher_lock:
            _open.discard(self)
        with self._lock:
            if not self._f.closed:
                self._f.flush()
                os.fsync(self._f.fileno())
                self._f.close()


__all__ = ["TlogWriter", "record", "STAMP"]
