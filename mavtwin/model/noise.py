"""Counter-based Gaussian noise: a pure function of (stream key, counter, index).

Each environment's noise is its own stream, keyed by its seed, so a batch of environments
can be drawn in one vectorised call and still give exactly what each would draw alone.
splitmix64 hashes the counter; Box-Muller turns two 32-bit halves into normals.
"""

from __future__ import annotations

import numpy as np

_GOLDEN = np.uint64(0x9E3779B97F4A7C15)
_M1 = np.uint64(0xBF58476D1CE4E5B9)
_M2 = np.uint64(0x94D049BB133111EB)
_TWO_PI = 2.0 * np.pi
_INV32 = 1.0 / 4294967296.0


def _mix(x: np.ndarray) -> np.ndarray:
    x = (x ^ (x >> np.uint64(30))) * _M1
    x = (x ^ (x >> np.uint64(27))) * _M2
    return x ^ (x >> np.uint64(31))


def stream_key(seed: int) -> np.uint64:
    """The key of one environment's noise stream."""
    with np.errstate(over="ignore"):
        return _mix(np.array([seed & 0xFFFFFFFFFFFFFFFF], dtype=np.uint64) + _GOLDEN)[0]


def standard_normal(keys: np.ndarray, counters: np.ndarray, size: int) -> np.ndarray:
    """Draws of N(0, 1): for each (key, counter) pair, ``size`` of them. Shape (E, size).

    ``keys`` and ``counters`` are (E,) uint64; a counter is used once per draw (the env
    advances it every slot), and the same (key, counter) always gives the same numbers.
    """
    half = (size + 1) // 2
    with np.errstate(over="ignore"):
        base = _mix(keys[:, None] ^ (counters[:, None] * _GOLDEN)) + np.arange(half, dtype=np.uint64)[None, :] * _GOLDEN
        h = _mix(base)
    # float32 transcendentals: 30x faster here than float64, and ample for noise
    u1 = ((h >> np.uint64(32)).astype(np.float32) + np.float32(1.0)) * np.float32(_INV32)  # (0, 1]
    u2 = (h & np.uint64(0xFFFFFFFF)).astype(np.float32) * np.float32(_INV32 * _TWO_PI)  # [0, 2 pi)
    r = np.sqrt(np.float32(-2.0) * np.log(u1))
    z = np.empty((len(keys), 2 * half))
    np.multiply(r, np.cos(u2), out=z[:, :half])
    np.multiply(r, np.sin(u2), out=z[:, half:])
    return z[:, :size]
