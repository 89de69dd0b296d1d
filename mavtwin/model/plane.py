"""The scenario's plane and a vehicle's local NED frame (pure).

The plane is x east, y north, metres from the area's corner; a vehicle's home is the hangar,
so its NED position (north, east, down) sits at hangar + (east, north). Height is -down.
"""

from __future__ import annotations

import numpy as np


def ned_to_plane(north_east: np.ndarray, hangar_xy: np.ndarray) -> np.ndarray:
    """(..., 2) of (north, east) metres from home -> (..., 2) plane positions."""
    ne = np.asarray(north_east, dtype=float)
    return np.asarray(hangar_xy, dtype=float) + ne[..., ::-1]


def plane_to_ne(vec_xy: np.ndarray) -> np.ndarray:
    """A plane vector (..., 2) of (east, north) -> the same vector as (north, east)."""
    return np.asarray(vec_xy, dtype=float)[..., ::-1]


def observe(xy: np.ndarray, sc) -> np.ndarray:
    """Normalised UAV positions in [0, 1], flattened to (..., 2M), float32."""
    size = np.array(sc.size_m)
    return (xy / size).reshape(*xy.shape[:-2], xy.shape[-2] * xy.shape[-1]).astype(np.float32)
