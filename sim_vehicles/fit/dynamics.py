"""Fit the position controller's response (``response.Response``) to a flight's velocity set-points.

Each run of set-points (one following another within the set-point timeout) is a segment:
the model starts it from the estimate's first sample (flying what the estimate says, nothing
left to shape) and flies the logged set-points at their times; the fit minimises the RMS of
the model's horizontal velocity against the estimate's at every sample, over the shaper's
acceleration and jerk and the airframe's lag (log-space Nelder-Mead). The vertical pair is
fitted only where the set-points asked for vertical motion; otherwise it is left as it was
and the fit says so.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from .. import response
from ..response import Response
from .nelder_mead import minimise
from .series import Series


@dataclass(frozen=True)
class Segment:
    setpoints: np.ndarray  # t, vx, vy, vz
    samples: np.ndarray  # t, x, y, z, vx, vy, vz


def segments(s: Series, timeout_s: float) -> list[Segment]:
    sp, smp = s.setpoints, s.samples
    if len(sp) == 0:
        return []
    out, start = [], 0
    for i in range(1, len(sp) + 1):
        if i == len(sp) or sp[i, 0] - sp[i - 1, 0] > timeout_s:
            t0, t1 = sp[start, 0], sp[i - 1, 0] + min(timeout_s, 1.0)
            inside = smp[(smp[:, 0] >= t0) & (smp[:, 0] <= t1)]
            if len(inside) >= 5:
                out.append(Segment(sp[start:i], inside))
            start = i
    return out


def simulate(seg: Segment, r: Response) -> np.ndarray:
    """The model's velocity at each of the segment's samples after the first (rows: vx, vy, vz)."""
    smp, sp = seg.samples, seg.setpoints
    pos = tuple(smp[0, 1:4])
    v = cv = tuple(smp[0, 4:7])
    ca, i = (0.0, 0.0, 0.0), response._held(cv, r)
    t = smp[0, 0]
    k = int(np.searchsorted(sp[:, 0], t, side="right")) - 1
    out = []
    for row in smp[1:]:
        while t < row[0]:  # fly to the sample, switching set-point where the log did
            nxt = sp[k + 1, 0] if k + 1 < len(sp) else math.inf
            until = min(row[0], nxt)
            target = tuple(sp[k, 1:4]) if k >= 0 else cv
            pos, v, cv, ca, _, i = response.advance(pos, v, cv, ca, target, r, until - t, i)
            t = until
            if t >= nxt:
                k += 1
        out.append(v)
    return np.array(out)


def rms(segs: list[Segment], r: Response, axes=(0, 1)) -> float:
    err, n = 0.0, 0
    for seg in segs:
        d = simulate(seg, r)[:, axes] - seg.samples[1:, [4 + a for a in axes]]
        err += float((d * d).sum())
        n += d.size
    return math.sqrt(err / n) if n else math.nan


@dataclass
class DynamicsFit:
    response: Response
    rms_before: float
    rms_after: float
    rms_z_before: float
    rms_z_after: float
    segments: int
    samples: int
    vertical_fitted: bool


Bounds = dict[str, tuple[float, float]]
"""Per ``Response`` field, the range its parameter allows."""


def _within(b: Bounds, name: str, v: float) -> float:
    lo, hi = b.get(name, (1e-3, 1e3))
    return min(max(v, lo), hi)


def fit(logs: list[Series], start: Response, bounds: Bounds, timeout_s: float = 3.0, loop: bool = False) -> DynamicsFit:
    """``loop``: fit the velocity loop's drag and integral too (PX4's SIH airframe). Several logs
    are fitted as one: their runs of set-points pooled."""
    segs = [g for s in logs for g in segments(s, timeout_s)]
    if not segs:
        raise ValueError("no run of velocity set-points with the estimate's samples in it: nothing to fit the dynamics to")
    n = sum(len(g.samples) - 1 for g in segs)

    names = ("accel_xy", "jerk_xy", "lag_s") + (("drag", "integral") if loop else ())
    lo = np.log([max(bounds.get(n, (1e-3, 1e3))[0], 0.02) for n in names])
    hi = np.log([bounds.get(n, (1e-3, 1e3))[1] for n in names])

    def horizontal(u) -> Response:  # u in R^n -> each field inside its range (a logistic map of log-space)
        x = lo + (hi - lo) / (1.0 + np.exp(-np.asarray(u)))
        return replace(start, **{n: float(v) for n, v in zip(names, np.exp(x))})

    def to_u(resp: Response) -> np.ndarray:
        x = np.clip(np.log([max(getattr(resp, n), 0.02) for n in names]), lo + 1e-6, hi - 1e-6)
        return -np.log((hi - lo) / (x - lo) - 1.0)

    # several starts (the defaults, then a spread), each polished once more from its end: the
    # loop's terms trade against one another and a single simplex stalls on a ridge
    best = None
    for u0 in [to_u(start)] + [np.full(len(names), c) for c in (-1.5, 0.0, 1.5)]:
        u, f = minimise(lambda u: rms(segs, horizontal(u)), u0, step=1.0, iters=60 * len(names))
        u, f = minimise(lambda u: rms(segs, horizontal(u)), u, step=0.3, iters=60 * len(names))
        if best is None or f < best[1]:
            best = (u, f)
    r = horizontal(best[0])
    moves_z = any(np.ptp(g.setpoints[:, 3]) > 0.3 or abs(g.setpoints[:, 3]).max() > 0.3 for g in segs)
    z_before = rms(segs, start, (2,))
    if moves_z:
        znames = ("accel_z", "jerk_z", "lag_z_s")
        zlo = np.log([max(bounds.get(n, (1e-3, 1e3))[0], 0.02) for n in znames])
        zhi = np.log([bounds.get(n, (1e-3, 1e3))[1] for n in znames])

        def vertical(u) -> Response:
            x = zlo + (zhi - zlo) / (1.0 + np.exp(-np.asarray(u)))
            return replace(r, **{n: float(v) for n, v in zip(znames, np.exp(x))})

        zbest = None
        for u0 in (np.full(3, c) for c in (-1.5, 0.0, 1.5)):
            u, f = minimise(lambda u: rms(segs, vertical(u), (2,)), u0, step=1.0, iters=180)
            if zbest is None or f < zbest[1]:
                zbest = (u, f)
        r = vertical(zbest[0])
    return DynamicsFit(r, rms(segs, start), rms(segs, r), z_before, rms(segs, r, (2,)), len(segs), n, moves_z)
