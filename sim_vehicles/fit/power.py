"""Fit the airframe's power model (``battery.power_w``) to a flight's battery power.

Least squares of the logged volts x amps, in the air (over 1 m), on the estimate's motion at the same instant
(interpolated): hover power, a term in the horizontal speed squared, one in the climb rate, and one in
the upward acceleration (the estimate's climb rate differentiated).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .series import Series

MIN_SAMPLES = 30
"""Fewer battery samples in the air than this fit no power model (three terms, noisy samples)."""


@dataclass
class PowerFit:
    hover_w: float
    drag_w_per_ms2: float
    climb_w_per_ms: float
    accel_w_per_ms2: float
    rms_w: float
    samples: int


def _rows(s: Series) -> tuple[np.ndarray, np.ndarray]:
    """(the model's columns, the watts) at this log's battery samples in the air."""
    pw, smp = s.power, s.samples
    if len(pw) == 0:
        return np.zeros((0, 4)), np.zeros(0)
    t = pw[:, 0]
    alt = -np.interp(t, smp[:, 0], smp[:, 3])
    inside = (t >= smp[0, 0]) & (t <= smp[-1, 0]) & (pw[:, 1] > 1.0) & (alt > 1.0)  # flying: the motors lift it
    t, w = t[inside], pw[inside, 1]
    vx, vy, vz = (np.interp(t, smp[:, 0], smp[:, k]) for k in (4, 5, 6))
    up = np.gradient(-smp[:, 6], smp[:, 0]) if len(smp) > 1 else np.zeros(len(smp))
    return np.column_stack([np.ones_like(t), vx * vx + vy * vy, np.maximum(-vz, 0.0), np.interp(t, smp[:, 0], up)]), w


def fit(logs: list[Series]) -> PowerFit | None:
    """None where the logs have no current (PX4 SITL's SIH reports none) or too little of it."""
    rows = [_rows(s) for s in logs]
    cols, w = np.vstack([c for c, _ in rows]), np.concatenate([x for _, x in rows])
    if len(w) < MIN_SAMPLES:
        return None
    coef, *_ = np.linalg.lstsq(cols, w, rcond=None)
    coef = np.maximum(coef, 0.0)  # no negative drag, climb or acceleration power
    resid = w - cols @ coef
    return PowerFit(float(coef[0]), float(coef[1]), float(coef[2]), float(coef[3]), float(np.sqrt(np.mean(resid * resid))),
                    int(len(w)))
