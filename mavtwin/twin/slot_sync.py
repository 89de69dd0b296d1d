"""The slot protocol, sans-IO: when a slot is over, and how stale each mirror went into it.

A slot ends, for each vehicle, with a position sample stamped at least at the slot's end on
the vehicle's own clock (time_boot_ms):
- lockstep: the end is the lockstep clock's time after the advance (every vehicle shares it);
- free-running: the end is the vehicle's last sample plus tau.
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
    """This slot's end per vehicle, ms of its own clock."""

    def __post_init__(self) -> None:
        self.stale_slots = self.stale_slots or [0] * self.n
        self.max_stale_ms = self.max_stale_ms or [0] * self.n

    def begin_lockstep(self, clock_ms: int) -> None:
        """After the advance: every vehicle's slot ends at the clock's new time."""
        self.ends = [clock_ms] * self.n

    def begin_free(self, mirrors) -> None:
        """Free-running: each vehicle's slot ends tau after its last sample."""
        self.ends = [m.position_ms + self.tau_ms for m in mirrors]

    def done(self, mirrors, lost: list[bool]) -> bool:
        """Every vehicle has its end-of-slot sample, or is lost (which the caller raises)."""
        return all(m.position_ms >= e or gone for m, e, gone in zip(mirrors, self.ends, lost))

    def finish(self, mirrors) -> None:
        """Count the slot, and each mirror that goes on with an older sample."""
        self.slots += 1
        for i, (m, e) in enumerate(zip(mirrors, self.ends)):
            if m.position_ms < e:
                self.stale_slots[i] += 1
                self.max_stale_ms[i] = max(self.max_stale_ms[i], e - max(m.position_ms, 0))

    def staleness(self, lost_frames: list[int]) -> dict:
        """How often a mirror went into a slot without that slot's sample, and by how much; and
        the frames the vehicles' sequence numbers say were lost on the way."""
        return {"slots": self.slots, "stale_slots": list(self.stale_slots), "max_stale_ms": list(self.max_stale_ms),
                "lost_frames": list(lost_frames)}
