"""Play a log's vehicle-side frames back over UDP with their original timing / speed, so a
ground station (MAVProxy, MAVSDK, QGC, pymavlink) watches a past flight as if live.

Only frames from vehicles are sent, one per datagram; what the ground side said is not
replayed, and nothing that arrives is answered: a served log is a recording.
"""

from __future__ import annotations

import math
import socket
import time

from mavtwin.tlog.flight import Flight
from sim_vehicles.wire.errors import BadValue
from sim_vehicles.wire.tlog_read import Tlog
from sim_vehicles.wire.urls import parse


def serve(log: Tlog, fl: Flight, url: str, speedup: float = 1.0, sleep=time.sleep, clock=time.monotonic) -> int:
    """Send to ``udpout:HOST:PORT`` (where the ground station listens) ``speedup`` times as
    fast as recorded; returns frames sent."""
    if not (speedup > 0 and math.isfinite(speedup)):
        raise BadValue(f"--speedup must be a positive number, got {speedup}")
    u = parse(url, ("udpout",), "--serve URL (where the ground station listens)")
    frames = [f for f in log.frames if f.src[0] in fl.vehicles]
    if not frames:
        return 0
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    try:
        t0, start = frames[0].t_us, clock()
        for f in frames:
            due = start + (f.t_us - t0) / 1e6 / speedup
            wait = due - clock()
            if wait > 0:
                sleep(wait)
            sock.sendto(f.raw, (u.host, u.port))
    finally:
        sock.close()
    return len(frames)
