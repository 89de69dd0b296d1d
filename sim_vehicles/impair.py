"""A lossy link, seeded: loss, duplication, delay, jitter and reordering of datagrams (pure).

``ImpairedPath.plan(datagram)`` says what the network does with one datagram: a list of
(delay in seconds, datagram), empty when it is lost, two entries when it is duplicated. A
reordered datagram is held back by one extra maximum delay, so the ones after it overtake
it. Each path (a vehicle's uplink or downlink) draws from its own stream of the seed, so a
run is repeatable.
"""

from __future__ import annotations

import random
from dataclasses import dataclass, fields

from .wire.errors import BadValue


@dataclass(frozen=True)
class Impairment:
    loss: float = 0.0
    """Probability that a datagram is dropped."""
    duplicate: float = 0.0
    """Probability that a delivered datagram arrives twice."""
    reorder: float = 0.0
    """Probability that a delivered datagram is overtaken by the next ones."""
    delay_ms: float = 0.0
    jitter_ms: float = 0.0
    """Uniform extra delay in [0, jitter_ms]."""
    seed: int = 0

    def __post_init__(self) -> None:
        for f in ("loss", "duplicate", "reorder"):
            v = getattr(self, f)
            if not 0.0 <= v <= 1.0:
                raise BadValue(f"impairment {f} is a probability in [0, 1], got {v}")
        for f in ("delay_ms", "jitter_ms"):
            v = getattr(self, f)
            if not 0.0 <= v <= 10_000:
                raise BadValue(f"impairment {f} must be in [0, 10000] ms, got {v}")

    @property
    def active(self) -> bool:
        return any((self.loss, self.duplicate, self.reorder, self.delay_ms, self.jitter_ms))

    @classmethod
    def parse(cls, text: str) -> Impairment:
        """``loss=0.2,delay_ms=20,jitter_ms=10,duplicate=0.01,reorder=0.05,seed=3``."""
        known = {f.name: f.type for f in fields(cls)}
        kw = {}
        for part in filter(None, (p.strip() for p in text.split(","))):
            name, sep, value = part.partition("=")
            if not sep or name not in known:
                raise BadValue(f"impairment wants NAME=VALUE with NAME one of {sorted(known)}, got {part!r}")
            try:
                kw[name] = int(value) if name == "seed" else float(value)
            except ValueError:
                raise BadValue(f"impairment {name}: {value!r} is not a number") from None
        return cls(**kw)


class ImpairedPath:
    def __init__(self, imp: Impairment, stream: str) -> None:
        self.imp = imp
        self.rng = random.Random(f"{imp.seed}:{stream}")
        self.lost = self.duplicated = self.reordered = 0

    def plan(self, datagram: bytes) -> list[tuple[float, bytes]]:
        imp, rng = self.imp, self.rng
        if rng.random() < imp.loss:
            self.lost += 1
            return []
        base = imp.delay_ms + rng.uniform(0.0, imp.jitter_ms)
        if rng.random() < imp.reorder:
            self.reordered += 1
            base += imp.delay_ms + imp.jitter_ms + 1.0
        out = [(base / 1000.0, datagram)]
        if rng.random() < imp.duplicate:
            self.duplicated += 1
            out.append(((base + rng.uniform(0.0, imp.jitter_ms + 1.0)) / 1000.0, datagram))
        return out

    def counts(self) -> dict:
        return {"lost": self.lost, "duplicated": self.duplicated, "reordered": self.reordered}
