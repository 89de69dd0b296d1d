"""The number of physical UAVs over a training run: a K schedule (pure).

Written ``K0@0,K1@S1,K2@S2,...``: K0 physical UAVs from transition 0, K1 from transition
S1, and so on; a point may be a share of the run instead, ``0@10%``. A plain ``K`` is the
constant schedule ``K@0``, the paper's fixed K. K never rises: the physical UAVs fly first,
teach the twin (calibration), and then become virtual on the calibrated model. A change
takes effect at the first episode end at or after its transition, since an episode is
flown by one fleet; ``uav_slots`` counts the physical UAV-slots so applied.
"""

from __future__ import annotations

from dataclasses import dataclass

from mavtwin.errors import ConfigError


def _bad(text: str, why: str) -> ConfigError:
    return ConfigError(f"bad physical schedule {text!r}: {why} (write K, or K0@0,K1@STEP[,...], a STEP may be a share like 10%)")


@dataclass(frozen=True)
class KSchedule:
    points: tuple[tuple[int, float], ...]
    """(K, from) pairs, ``from`` ascending from 0: a transition count, or a share of the run
    in (0, 1] where ``share`` says so."""
    share: tuple[bool, ...] = ()

    @classmethod
    def parse(cls, text: str | int) -> KSchedule:
        if isinstance(text, int) or str(text).strip().lstrip("-").isdigit():
            k = int(text)
            if k < 0:
                raise _bad(str(text), "K must be a whole number >= 0")
            return cls(((k, 0.0),), (False,))
        points, share = [], []
        for part in str(text).split(","):
            k_text, at, when = part.strip().partition("@")
            if not at or not k_text.strip().isdigit():
                raise _bad(text, f"{part.strip()!r} is not K@STEP")
            when = when.strip()
            pct = when.endswith("%")
            try:
                v = float(when[:-1]) / 100 if pct else float(int(when))
            except ValueError:
                raise _bad(text, f"{when!r} is not a transition count or a share") from None
            if pct and not 0 < v <= 1:
                raise _bad(text, f"the share {when} is outside (0, 100 %]")
            points.append((int(k_text), v))
            share.append(pct)
        return cls(tuple(points), tuple(share)).checked(str(text))

    def checked(self, text: str) -> KSchedule:
        if self.points[0][1] != 0 or self.share[0]:
            raise _bad(text, "the first point must be at transition 0")
        if any(v < 0 for _, v in self.points):
            raise _bad(text, "a transition count must be >= 0")
        ks = [k for k, _ in self.points]
        if any(b > a for a, b in zip(ks, ks[1:])):
            raise _bad(text, "K may only fall (the physical UAVs fly first, then become virtual)")
        return self

    @property
    def first(self) -> int:
        """K at the start: the most physical UAVs the run flies at once."""
        return self.points[0][0]

    @property
    def constant(self) -> bool:
        return len(self.points) == 1

    def starts(self, steps: int) -> list[tuple[int, int]]:
        """(K, first transition) per phase, shares resolved against a run of ``steps``;
        strictly ascending (``ConfigError`` where two points land on one transition)."""
        out = [(k, round(v * steps) if s else int(v)) for (k, v), s in zip(self.points, self.share)]
        if any(b[1] <= a[1] for a, b in zip(out, out[1:])):
            raise ConfigError(f"bad physical schedule {self.text()!r}: its points must be at ascending transitions "
                              f"(in a run of {steps}: {[t for _, t in out]})")
        return out

    def k_at(self, step: int, steps: int) -> int:
        """K in effect from transition ``step`` on (of a run of ``steps``)."""
        return [k for k, t in self.starts(steps) if t <= step][-1]

    def text(self) -> str:
        """Its written form (what ``parse`` reads back)."""
        if self.constant:
            return str(self.first)
        return ",".join(f"{k}@{f'{100 * v:g}%' if s else int(v)}" for (k, v), s in zip(self.points, self.share))
