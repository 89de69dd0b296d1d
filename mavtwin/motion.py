"""The heading -> motion rule and the joint action encoding. Pure.

Headings: 0 = north (+y), 1 = east (+x), 2 = south, 3 = west. A joint action a in [0, 4^M)
gives UAV j the heading (a // 4^j) % 4.
"""

from __future__ import annotations

import numpy as np

#: unit vectors (dx east, dy north) per heading
HEADING_XY = np.array([[0.0, 1.0], [1.0, 0.0], [0.0, -1.0], [-1.0, 0.0]])


def decode(actions: np.ndarray, m: int) -> np.ndarray:
    """Joint actions (...) -> headings (..., M)."""
    a = np.asarray(actions, dtype=np.int64)
    return (a[..., None] // (4 ** np.arange(m))) % 4


def encode(headings: np.ndarray) -> np.ndarray:
    """Headings (..., M) -> joint actions (...)."""
    h = np.asarray(headings, dtype=np.int64)
    return (h * (4 ** np.arange(h.shape[-1]))).sum(axis=-1)


def move(xy: np.ndarray, headings: np.ndarray, step_m: float, size_xy: tuple[float, float]) -> np.ndarray:
    """Each UAV moves step_m along its heading, clipped to the area [0, W] x [0, H]."""
    nxt = xy + step_m * HEADING_XY[headings]
    return np.clip(nxt, 0.0, np.asarray(size_xy))
