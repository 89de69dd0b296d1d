"""Traffic accounting on the wire: the measured synchronisation cost of one vehicle link."""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass, field

from sim_vehicles.wire.upstream_ids import name_of


@dataclass
class Traffic:
    bytes_in: int = 0
    """Every byte received from the vehicle's address, good frames or not."""
    bytes_out: int = 0
    msgs_in: int = 0
    msgs_out: int = 0
    by_type_in: Counter = field(default_factory=Counter)
    by_type_out: Counter = field(default_factory=Counter)
    bytes_by_type_in: Counter = field(default_factory=Counter)
    bytes_by_type_out: Counter = field(default_factory=Counter)
    lost: int = 0
    """Frames missing from the vehicle's sequence numbers (gaps; reorders are not loss)."""
    unknown_system: int = 0
    """Well-formed frames from a system id other than the vehicle's: counted, ignored."""
    unknown_ids: Counter = field(default_factory=Counter)
    """Frames received of ids the twin's dialect lacks, by name (upstream's where it has one,
    ``wire.upstream_ids``): PX4's EVENT and the like. Counted as received, read no further."""
    reordered: int = 0
    """Frames that came after a later one (counted as lost when the gap opened, then taken back)."""
    _last_seq: dict = field(default_factory=dict, repr=False)
    _missing: dict = field(default_factory=dict, repr=False)
    """Per source, the sequence numbers of the open gaps: a late frame that fills one is no loss."""

    def datagram_in(self, nbytes: int) -> None:
        self.bytes_in += nbytes

    def message_in(self, msg) -> None:
        t = msg.get_type()
        if t.startswith("UNKNOWN_"):
            t = name_of(msg.msg_id)
            self.unknown_ids[t] += 1
        self.msgs_in += 1
        self.by_type_in[t] += 1
        self.bytes_by_type_in[t] += len(msg.get_msgbuf())
        src = (msg.get_srcSystem(), msg.get_srcComponent())
        seq = msg.get_seq()
        last = self._last_seq.get(src)
        if last is None:
            self._last_seq[src] = seq
            return
        gap = (seq - last - 1) & 0xFF
        missing = self._missing.setdefault(src, set())
        if gap < 128:
            self.lost += gap
            self._last_seq[src] = seq
            missing.update((last + k) & 0xFF for k in range(1, gap + 1))
            # a gap more than half the sequence space behind can no longer be told from a new one
            missing.difference_update({m for m in missing if (seq - m) & 0xFF >= 128})
        elif seq in missing:  # a larger "gap" is a late or repeated frame: a late one fills its gap
            missing.discard(seq)
            self.lost -= 1
            self.reordered += 1

    def message_out(self, msg, nbytes: int) -> None:
        t = msg.get_type()
        self.bytes_out += nbytes
        self.msgs_out += 1
        self.by_type_out[t] += 1
        self.bytes_by_type_out[t] += nbytes

    @property
    def total_bytes(self) -> int:
        return self.bytes_in + self.bytes_out

    def as_dict(self) -> dict:
        return {
            "bytes_in": self.bytes_in,
            "bytes_out": self.bytes_out,
            "msgs_in": self.msgs_in,
            "msgs_out": self.msgs_out,
            "lost": self.lost,
            "reordered": self.reordered,
            "unknown_system": self.unknown_system,
            "unknown_ids": dict(self.unknown_ids),
            "by_type_in": dict(self.by_type_in),
            "by_type_out": dict(self.by_type_out),
        }
