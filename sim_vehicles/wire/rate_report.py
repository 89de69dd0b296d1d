"""The rate report: what a physical UAV measured of its users' links, over MAVLink. This is
its float format; ``compact_report`` is the same measurement quantized into one TUNNEL frame,
and the assembler below takes either.

Message: common DEBUG_FLOAT_ARRAY (id 350), sent by the vehicle's payload component
(``RATE_COMPID``, 191: the onboard computer) at the rate a ground station asks for with
SET_MESSAGE_INTERVAL addressed to that component. Why a common message and not a project
dialect: every MAVLink library, router, ground station and log tool already parses, forwards
and records it (pymavlink, MAVProxy, MAVSDK's passthrough, node-mavlink), so a real
companion computer can send it with a stock library, and a .tlog of it replays anywhere.

One report is N rates (bit/s/Hz, user 0..N-1) in chunks of ``PER_CHUNK``:
- ``name`` = "rates", ``array_id`` = ``FORMAT`` (1);
- ``time_usec`` = the vehicle's time since boot (µs) at which it measured: the time of the
  LOCAL_POSITION_NED sample it rides with, so the twin pairs the two;
- ``data[0]`` = N, ``data[1]`` = the first user's index in this chunk, ``data[2:]`` = that
  chunk's rates; the last chunk's unused values are 0 (MAVLink 2 trims them off the wire).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from . import compact_report
from .dialect import mavlink as m

RATE_COMPID = m.MAV_COMP_ID_ONBOARD_COMPUTER
RATES = m.MAVLINK_MSG_ID_DEBUG_FLOAT_ARRAY
"""The report's message id (what a ground station asks the payload component to stream)."""
NAME = b"rates"
FORMAT = 1
SLOTS = 58
PER_CHUNK = SLOTS - 2
MAX_USERS = 1 << 24  # indices travel as float32: exact up to 2^24
AHEAD_MS = 5_000
"""How far past the vehicle's own clock a report may be stamped (it rides with a position sample)."""


def encode(time_us: int, rates) -> list[m.MAVLink_debug_float_array_message]:
    """One report as its DEBUG_FLOAT_ARRAY chunks."""
    r = np.asarray(rates, dtype=float)
    n = len(r)
    if n > MAX_USERS:
        raise ValueError(f"a rate report holds at most {MAX_USERS} users (indices travel as float32), got {n}")
    out = []
    for first in range(0, n, PER_CHUNK):
        part = r[first:first + PER_CHUNK].tolist()
        data = [float(n), float(first), *part] + [0.0] * (PER_CHUNK - len(part))
        out.append(m.MAVLink_debug_float_array_message(int(time_us), NAME, FORMAT, data))
    return out


class BadReport(ValueError):
    """A rate report that makes no sense; the message says why in one line, ``kind`` which
    check it failed (what the twin counts drops by)."""

    def __init__(self, kind: str, detail: str) -> None:
        super().__init__(f"{kind} ({detail})")
        self.kind = kind


def is_report(msg) -> bool:
    """A rate report of either format: this module's DEBUG_FLOAT_ARRAY, or ``compact_report``'s TUNNEL."""
    if compact_report.is_compact(msg):
        return True
    if msg.get_msgId() != m.MAVLINK_MSG_ID_DEBUG_FLOAT_ARRAY:
        return False
    name = msg.name.encode() if isinstance(msg.name, str) else bytes(msg.name)
    return name.rstrip(b"\0") == NAME and msg.array_id == FORMAT


def chunk(msg, n_users: int) -> tuple[int, int, list[float]]:
    """(time_us, first user, rates) of one chunk, checked against the twin's N users;
    ``BadReport`` for NaN or infinite values, a negative rate, the wrong user count or an
    index out of range. Plain Python on the chunk's list: a twin takes one a UAV-slot per 56
    users, and numpy's per-call cost on 56 numbers was most of the check. A compact report's
    chunk is decoded first (``compact_report``; its levels cannot be negative or NaN)."""
    if compact_report.is_compact(msg):
        return _compact_chunk(msg, n_users)
    d = msg.data
    n, first = d[0], d[1]
    if not (math.isfinite(n) and math.isfinite(first)):
        raise BadReport("user count or index not finite", f"{n!r}, {first!r}")
    if n > MAX_USERS:
        raise BadReport("user count over the limit", f"{n:g} > {MAX_USERS}")
    if n != n_users:
        raise BadReport("wrong user count", f"reports {n:g} users, the scenario has {n_users}")
    if first != int(first) or not 0 <= first < n_users or int(first) % PER_CHUNK:
        raise BadReport("user index out of range", f"first user {first:g}: not in [0, {n_users}) on the {PER_CHUNK}-rate chunk grid")
    first = int(first)
    vals = list(d[2:2 + min(PER_CHUNK, n_users - first)])
    try:  # NaN and infinities carry into the sum (finite rates cannot overflow it); -inf + inf raises
        finite = math.isfinite(math.fsum(vals))
    except (ValueError, OverflowError):
        finite = False
    if not finite:
        raise BadReport("rate not finite", f"users {first}..{first + len(vals) - 1}")
    if min(vals) < 0:
        raise BadReport("negative rate", f"{min(vals):g}, users {first}..{first + len(vals) - 1}")
    return int(msg.time_usec), first, vals


def claimed_users(msg) -> int:
    """The user count a chunk of either format claims (0 where it claims none that makes sense):
    what a reader that does not know the scenario (a log replay) checks the chunk against."""
    if compact_report.is_compact(msg):
        return compact_report.claimed_users(msg)
    n = msg.data[0]
    return int(n) if math.isfinite(n) and 0 < n <= MAX_USERS else 0


def _compact_chunk(msg, n_users: int) -> tuple[int, int, list[float]]:
    try:
        t_ms, n, first, vals = compact_report.decode(msg)
    except ValueError as exc:
        raise BadReport("compact chunk malformed", str(exc)) from None
    if n != n_users:
        raise BadReport("wrong user count", f"reports {n} users, the scenario has {n_users}")
    return t_ms * 1000, first, vals


@dataclass
class ReportAssembler:
    """Chunks in, whole reports out (sans-IO): the newest complete report is ``rates`` at
    ``time_ms``. Chunks of an older time than the newest complete report are dropped as late."""

    n_users: int
    time_ms: int = -1
    rates: np.ndarray | None = None
    bad: dict = field(default_factory=dict)
    """Dropped chunks by reason (the first line of each kind is what a person is shown)."""
    _pending: dict = field(default_factory=dict, repr=False)

    def add(self, msg, clock_ms: int | None = None) -> str | None:
        """Take one DEBUG_FLOAT_ARRAY of ours; returns the reason if it was dropped.
        ``clock_ms``: the vehicle's newest time_boot_ms; a report stamped more than
        ``AHEAD_MS`` past it is refused, or one forged far in the future would make every
        true report after it look late."""
        try:
            t_us, first, vals = chunk(msg, self.n_users)
            if clock_ms is not None and clock_ms >= 0 and t_us // 1000 > clock_ms + AHEAD_MS:
                raise BadReport("stamped ahead of the vehicle's clock", f"{t_us // 1000} ms against {clock_ms} ms")
        except BadReport as exc:
            self.bad[exc.kind] = self.bad.get(exc.kind, 0) + 1
            return str(exc)
        t_ms = t_us // 1000
        if t_ms <= self.time_ms:
            return None
        if t_ms not in self._pending:
            self._pending[t_ms] = (np.empty(self.n_users), {})
        buf, firsts = self._pending[t_ms]
        buf[first:first + len(vals)] = vals
        firsts[first] = len(vals)
        if sum(firsts.values()) == self.n_users:  # every chunk of it came (chunks of one format lie on one grid)
            self.time_ms, self.rates = t_ms, buf
            self._pending = {t: b for t, b in self._pending.items() if t > t_ms}
        elif len(self._pending) > 8:  # chunks of reports that never completed (a lost chunk)
            self._pending.pop(min(self._pending))
        return None

    @property
    def dropped(self) -> int:
        return sum(self.bad.values())
