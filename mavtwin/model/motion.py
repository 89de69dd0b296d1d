"""Headings, the heading -> motion rule and the joint action encoding (pure).

Headings: 0 = north (+y), 1 = east (+x), 2 = south, 3 = west. Inside the trainer an action
is one heading per UAV, shape (..., M). The joint integer a in [0, 4^M) exists only at the
Gymnasium boundary and in the joint Q head: UAV j takes the heading (a // 4^j) % 4.
"""

from __future__ import annotations

import numpy as np

NORTH, EAST, SOUTH, WEST = 0, 1, 2, 3
HEADINGS = 4
#: unit vectors (dx east, dy north) per heading: the one heading table
HEADING_XY = np.array([[0.0, 1.0], [1.0, 0.0], [0.0, -1.0], [-1.0, 0.0]])
assert all(HEADING_XY[h].tolist() == xy for h, xy in ((NORTH, [0, 1]), (EAST, [1, 0]), (SOUTH, [0, -1]), (WEST, [-1, 0])))


def joint_weights(m: int) -> np.ndarray:
    """The digit weight of each UAV's heading in the joint integer: 4^j."""
    return HEADINGS ** np.arange(m, dtype=np.int64)


def decode(actions, m: int) -> np.ndarray:
    """Joint actions (...) -> headings (..., M)."""
    a = np.asarray(actions, dtype=np.int64)
    return (a[..., None] // joint_weights(m)) % HEADINGS


def encode(headings) -> np.ndarray:
    """Headings (..., M) -> joint actions (...)."""
    h = np.asarray(headings, dtype=np.int64)
    return (h * joint_weights(h.shape[-1])).sum(axis=-1)


def move(xy: np.ndarray, headings: np.ndarray, step_m: float, size_xy: tuple[float, float]) -> np.ndarray:
    """Each UAV moves step_m along its heading, clipped to the area [0, W] x [0, H]."""
    nxt = xy + step_m * HEADING_XY[headings]
    return np.clip(nxt, 0.0, np.asarray(size_xy))
