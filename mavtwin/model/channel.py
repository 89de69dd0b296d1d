"""The rate model (eq.1) and the twin's noise models (eq.2, eq.5): pure, vectorised functions.

Shapes: users (N, 2); UAV positions (..., M, 2) in metres; rates (..., N, M) in bit/s/Hz.
Any leading batch shape works.
"""

from __future__ import annotations

import numpy as np

from mavtwin.model.scenario import Channel


def distance_sq(uav_xy: np.ndarray, users: np.ndarray, height_m: float) -> np.ndarray:
    """Squared 3-D distance L_ij^2, shape (..., N, M). Users are (N, 2), shared by the batch."""
    dx = users[:, 0, None] - uav_xy[..., None, :, 0]
    dy = users[:, 1, None] - uav_xy[..., None, :, 1]
    return dx * dx + dy * dy + height_m * height_m


def distance_sq_by_uav(uav_xy: np.ndarray, users: np.ndarray, height_m: float) -> np.ndarray:
    """``distance_sq`` laid out UAV-major, (..., M, N): the same values, bit for bit. Why:
    a min or argmin over the M UAVs then runs along whole rows of N users, ~20x faster in
    numpy than over a last axis of 4; and in-place squares halve the temporaries."""
    dx = uav_xy[..., 0, None] - users[:, 0]
    dx *= dx
    dy = uav_xy[..., 1, None] - users[:, 1]
    dy *= dy
    dx += dy
    dx += height_m * height_m
    return dx


def nearest_uav(l2_by_uav: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Each user's nearest UAV and its squared distance, from (..., M, N): the argmin and the
    min over M in one pass of M - 1 row comparisons (a tie goes to the lower index, as with
    argmin). numpy's argmin over a non-last axis copies the array first: 4x slower here."""
    dmin = l2_by_uav[..., 0, :].copy()
    best = np.zeros(dmin.shape, dtype=np.intp)
    for j in range(1, l2_by_uav.shape[-2]):
        row = l2_by_uav[..., j, :]
        np.copyto(best, j, where=row < dmin)
        np.minimum(dmin, row, out=dmin)
    return best, dmin


def rate_from_dist_sq(l2: np.ndarray, ch: Channel) -> np.ndarray:
    """r = log2(1 + g0 (L0/L)^theta p / sigma^2), from L^2."""
    return np.log2(1.0 + ch.snr_at_l0 * (ch.l0_m * ch.l0_m / l2) ** (ch.theta / 2.0))


def rates(uav_xy: np.ndarray, users: np.ndarray, height_m: float, ch: Channel) -> np.ndarray:
    """Physical rates r_ij (eq.1), shape (..., N, M)."""
    return rate_from_dist_sq(distance_sq(uav_xy, users, height_m), ch)


def sum_rate(r: np.ndarray) -> np.ndarray:
    """Each user takes its best UAV; the slot reward is the sum over users. Shape (...)."""
    return r.max(axis=-1).sum(axis=-1)


def sum_rate_noiseless(uav_xy: np.ndarray, users: np.ndarray, height_m: float, ch: Channel) -> np.ndarray:
    """sum_i max_j r_ij without forming every log: r is decreasing in L, so max_j r = r(min_j L)."""
    return rate_from_dist_sq(distance_sq(uav_xy, users, height_m).min(axis=-1), ch).sum(axis=-1)


def per_uav_rates(r: np.ndarray) -> np.ndarray:
    """Rate each UAV delivers: the sum over the users it serves (their best UAV), shape (..., M)."""
    best = r.argmax(axis=-1)
    return sum_by_uav(np.take_along_axis(r, best[..., None], axis=-1)[..., 0], best, r.shape[-1])


def sum_by_uav(values: np.ndarray, uav: np.ndarray, m: int) -> np.ndarray:
    """Per-user values (..., N) summed by the UAV each user is given (``uav``, (..., N) in 0..M-1),
    shape (..., M). One bincount: a mask per UAV cost 7x more for one env, 2.6x for 128."""
    lead = values.shape[:-1]
    rows = np.arange(int(np.prod(lead, dtype=np.int64)))[:, None] * m
    flat = np.bincount((rows + uav.reshape(rows.shape[0], -1)).ravel(), values.ravel(), minlength=rows.shape[0] * m)
    return flat.reshape(*lead, m)


def noisy_per_pair(r_virtual: np.ndarray, delta: float, std_normal: np.ndarray) -> np.ndarray:
    """Eq.2: r_ij + N(0, delta), for the virtual UAVs' columns. ``std_normal`` has their shape."""
    return r_virtual + np.sqrt(delta) * std_normal


def noisy_reward(sum_r: np.ndarray, n_virtual: int, delta: float, std_normal: np.ndarray) -> np.ndarray:
    """Eq.5 with the paper's slip corrected: sum rate + N(0, (M-K) delta), one draw per slot (only
    the virtual UAVs are noisy)."""
    return sum_r + np.sqrt(n_virtual * delta) * std_normal
