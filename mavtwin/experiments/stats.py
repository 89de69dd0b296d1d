"""Means with 95 % confidence intervals over seeds (Student t), the one verdict rule for a
paired comparison, and a moving average.

The verdict rule: a claim is the sign of a paired difference over common seeds (both
configurations trained under the same seed share the network's initialisation, the
exploration stream and the noise key). Its 95 % interval decides: "agrees" when it excludes
0 in the claim's direction, "disagrees" when it excludes 0 the other way, else "not
resolved", with the smallest effect that this many seeds would detect (two-sided 5 %, 80 %
power).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

# two-sided 95 % Student-t quantiles by degrees of freedom (beyond 30: the normal's 1.96)
_T95 = {1: 12.706, 2: 4.303, 3: 3.182, 4: 2.776, 5: 2.571, 6: 2.447, 7: 2.365, 8: 2.306, 9: 2.262, 10: 2.228,
        12: 2.179, 15: 2.131, 20: 2.086, 25: 2.060, 30: 2.042}


# one-sided 80 % Student-t quantiles (the power term of the detectable effect)
_T80 = {1: 1.376, 2: 1.061, 3: 0.978, 4: 0.941, 5: 0.920, 6: 0.906, 7: 0.896, 8: 0.889, 9: 0.883, 10: 0.879,
        12: 0.873, 15: 0.866, 20: 0.860, 25: 0.856, 30: 0.854}

AGREES, DISAGREES, UNRESOLVED = "agrees", "disagrees", "not resolved"


def _quantile(table: dict, dof: int, beyond: float) -> float:
    if dof < 1:
        return math.nan
    return table[max(d for d in table if d <= dof)] if dof <= 30 else beyond


def t95(dof: int) -> float:
    return _quantile(_T95, dof, 1.96)


def t80(dof: int) -> float:
    return _quantile(_T80, dof, 0.842)


@dataclass(frozen=True)
class Paired:
    """A paired difference a - b over common seeds, and its verdict for a claim that it is
    positive (``direction`` +1) or negative (-1)."""

    mean: float
    half: float
    """Half-width of the 95 % interval (nan under 2 seeds)."""
    n: int
    mde: float
    """Minimum detectable effect at this seed count: (t95 + t80) sd / sqrt(n)."""
    verdict: str
    diffs: tuple[float, ...]

    @property
    def lo(self) -> float:
        return self.mean - self.half

    @property
    def hi(self) -> float:
        return self.mean + self.half

    def text(self, unit: str = "") -> str:
        ci = f"[{self.lo:.1f}, {self.hi:.1f}]" if math.isfinite(self.half) else "(no interval)"
        out = f"{self.mean:+.1f}{unit} (95 % interval {ci}, {self.n} seeds): **{self.verdict}**"
        if self.verdict == UNRESOLVED and math.isfinite(self.mde):
            out += f"; smallest effect {self.n} seeds detect: {self.mde:.1f}{unit}"
        return out


def paired(a, b, direction: int = 1, resolve: bool = True) -> Paired:
    """``a``, ``b``: per-seed values in the same seed order. ``resolve`` False (a smoke test)
    gives "not resolved" whatever the interval says."""
    d = np.asarray(list(a), dtype=float) - np.asarray(list(b), dtype=float)
    n = len(d)
    mean, half = mean_ci(d)
    sd = float(d.std(ddof=1)) if n > 1 else math.nan
    mde = (t95(n - 1) + t80(n - 1)) * sd / math.sqrt(n) if n > 1 else math.nan
    verdict = UNRESOLVED
    if resolve and math.isfinite(half):
        lo, hi = mean - half, mean + half
        if (lo > 0 and direction > 0) or (hi < 0 and direction < 0):
            verdict = AGREES
        elif (hi < 0 and direction > 0) or (lo > 0 and direction < 0):
            verdict = DISAGREES
    return Paired(float(mean), float(half), n, float(mde), verdict, tuple(float(x) for x in d))



def mean_ci(xs) -> tuple[float, float]:
    """(mean, half-width of the 95 % interval); the half-width is nan for one sample."""
    x = np.asarray(list(xs), dtype=float)
    if len(x) == 0:
        return math.nan, math.nan
    if len(x) == 1:
        return float(x[0]), math.nan
    return float(x.mean()), float(half_width(x))


def half_width(x, axis: int = 0):
    """Half-width of the 95 % interval of the mean over ``axis`` (seeds); nan for one sample."""
    x = np.asarray(x, dtype=float)
    n = x.shape[axis]
    return t95(n - 1) * x.std(axis=axis, ddof=1) / math.sqrt(n) if n > 1 else np.full(np.delete(x.shape, axis), math.nan)


def fmt_ci(x, signed: bool = False) -> str:
    """"mean ± half-width" over seeds, one decimal (the mean alone for one seed)."""
    m, h = mean_ci(np.asarray(x))
    mean = f"{m:+.1f}" if signed else f"{m:.1f}"
    return f"{mean} ± {h:.1f}" if np.isfinite(h) else mean
