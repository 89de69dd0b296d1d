"""The slot protocol, sans-IO: when a slot is over, and how stale each mirror went into it.

A slot ends, for each vehicle, with a position sample stamped at least at the slot's end on
the vehicle's own clock (time_boot_ms):
- lockstep: the end is the lockstep clock's time after the advance (every vehicle shares it);
- free-running: the ends lie on a grid of tau on the vehicle's clock, anchored at the sample
  the episode (or bring-up, or homing) ended on, or where the vehicle's clock stands when the
  first slot begins if that is later (PX4's OFFBOARD is confirmed by a heartbeat that may come
  most of a sample period after the settled sample: anchored there, the first slot would be
  cut short). The twin takes one sample per slot, and the
  first sample within half a sample period (tau/2 at one a slot) of an end closes the slot: so a slot lasts tau of vehicle time
  whatever the speedup, and the time the twin spends between slots does not stretch it. A twin
  slower than tau/2 of vehicle time finds the next end already sampled: that slot is late, and
  the grid re-anchors on the sample (counted).
The ACK of an advance is no proof, since UDP does not promise order. A vehicle whose sample
does not come (a lossy link) goes into the next slot with its last sample: its mirror is
stale for that slot, and counted. Time and the mirrors are arguments; nothing here waits.
"""

from __future__ import annotations

from dataclasses import dataclass, field


@dataclass
class SlotSync:
    n: int
    """Vehicles."""
    tau_ms: int
    slots: int = 0
    stale_slots: list[int] = field(default_factory=list)
    max_stale_ms: list[int] = field(default_factory=list)
    ends: list[int] = field(default_factory=list)
    """This slot's end per vehicle, ms of its own clock (empty: anchor on the next slot)."""
    late_slots: list[int] = field(default_factory=list)
    sample_ms: int = 0
    """The position stream's period (0: one sample per slot, tau)."""
    tol_ms: int = 0
    reports: bool = False
    """The vehicles' rate reports close a slot too (they ride with the position sample)."""
    stale_reports: list[int] = field(default_factory=list)
    """Slots a vehicle went into without that slot's rate report (its last one stood in)."""
    report_every: int = 1
    """Slots per rate report: the report stream restarts with the position's, at this period,
    so a report closes every ``report_every``-th slot after a realign and no other."""
    since: int = 0
    """Slots finished since the streams last restarted (``realign``)."""
    report_due: bool = True
    """The slot just finished was a report slot (the twin's model stands in for the others)."""

    def __post_init__(self) -> None:
        self.stale_slots = self.stale_slots or [0] * self.n
        self.max_stale_ms = self.max_stale_ms or [0] * self.n
        self.late_slots = self.late_slots or [0] * self.n
        self.stale_reports = self.stale_reports or [0] * self.n

    def realign(self) -> None:
        """The next free-running slot anchors on each vehicle's newest sample (after bring-up
        or homing, which the grid does not cover), and the report period counts from here."""
        self.ends, self.since = [], 0

    def begin_lockstep(self, clock_ms: int) -> None:
        """After the advance: every vehicle's slot ends at the clock's new time."""
        self.ends, self.tol_ms = [clock_ms] * self.n, 0

    def begin_free(self, mirrors, now_ms: list[int] | None = None) -> None:
        """Free-running: each vehicle's slot ends one tau on along its grid; a fresh grid starts
        at the newest sample, or at ``now_ms`` (each vehicle's clock, extrapolated) if later."""
        self.tol_ms = min(self.tau_ms, self.sample_ms or self.tau_ms) // 2
        if not self.ends:
            now_ms = now_ms or [0] * len(mirrors)
            self.ends = [max(m.position_ms, t) + self.tau_ms for m, t in zip(mirrors, now_ms)]
            return
        ends = []
        for i, (m, e) in enumerate(zip(mirrors, self.ends)):
            nxt = e + self.tau_ms
            if m.position_ms >= nxt - self.tol_ms:  # already sampled: the twin fell behind
                self.late_slots[i] += 1
                nxt = m.position_ms + self.tau_ms
            ends.append(nxt)
        self.ends = ends

    def done(self, mirrors, lost: list[bool]) -> bool:
        """Every vehicle has its end-of-slot sample (and report, on a report slot), or is lost
        (which the caller raises)."""
        return all(self.sampled(i, m) or gone for i, (m, gone) in enumerate(zip(mirrors, lost)))

    def sampled(self, i: int, m) -> bool:
        """Vehicle i's mirror ``m`` has this slot's end sample (and its report, on a report slot)."""
        e = self.ends[i] - self.tol_ms
        return m.position_ms >= e and (not self.reports or m.report_ms >= e or not self._due())

    def _due(self) -> bool:
        return (self.since + 1) % self.report_every == 0

    def finish(self, mirrors) -> None:
        """Count the slot, and each mirror that goes on with an older sample."""
        self.slots += 1
        self.report_due = self._due()
        self.since += 1
        for i, (m, e) in enumerate(zip(mirrors, self.ends)):
            if m.position_ms < e - self.tol_ms:
                self.stale_slots[i] += 1
                self.max_stale_ms[i] = max(self.max_stale_ms[i], e - max(m.position_ms, 0))
            if self.reports and self.report_due and m.report_ms < e - self.tol_ms:
                self.stale_reports[i] += 1

    def staleness(self, lost_frames: list[int]) -> dict:
        """How often a mirror went into a slot without that slot's sample, and by how much; and
        the frames the vehicles' sequence numbers say were lost on the way."""
        return {"slots": self.slots, "stale_slots": list(self.stale_slots), "max_stale_ms": list(self.max_stale_ms),
                "late_slots": list(self.late_slots), "lost_frames": list(lost_frames),
                **({"stale_reports": list(self.stale_reports)} if self.reports else {})}
