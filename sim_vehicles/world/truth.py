"""The true radio world: the rate a UAV really measures from each user at its true position.

``World.rates(xy)`` is the truth's eq.1: r_ij = log2(1 + g0_w (L0/L_ij)^theta_w p/sigma^2
x 10^(-loss_i(x_j)/10)), with the world's own exponent and g0 and its loss maps
(``maps``). It lives behind the wire: the simulator's vehicles report it over MAVLink, and
the trainer's in-process stand-in for the physical vehicles computes it directly. The
twin's model side never imports this package. With no departure the world computes the
paper's channel in the same floating-point steps as the twin, so its rates are the model's
to the bit.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..wire.scenario_file import uniform_users
from .maps import Grid, bilinear, loss_maps
from .spec import WorldFile, read_world


def snr_at_l0(g0_db: float, power_w: float, noise_dbm_per_hz: float, bandwidth_hz: float) -> float:
    noise_w = 10 ** ((noise_dbm_per_hz - 30) / 10) * bandwidth_hz
    return 10 ** (g0_db / 10) * power_w / noise_w


@dataclass(frozen=True)
class World:
    name: str
    users: np.ndarray
    """(N, 2) user positions in the scenario's plane, m."""
    height_m: float
    hangar_xy_m: tuple[float, float]
    theta: float
    snr_at_l0: float
    l0_m: float
    grid: Grid
    loss_db: np.ndarray | None
    """(N, ny, nx) extra loss per user over the UAV's position; None: none."""

    @classmethod
    def of(cls, wf: WorldFile) -> World:
        s, w = wf.shared, wf.spec
        users = np.array(s.user_xy, dtype=float).reshape(-1, 2) if s.user_xy else uniform_users(s.users, s.users_seed, s.size_m)
        grid = Grid.over(s.size_m, w.grid_m)
        g0 = s.g0_db if w.g0_db is None else w.g0_db
        return cls(wf.name, users, s.height_m, s.hangar_xy_m, s.theta if w.theta is None else w.theta,
                   snr_at_l0(g0, s.power_w, s.noise_dbm_per_hz, s.bandwidth_hz), s.l0_m, grid, loss_maps(w, users, grid))

    @property
    def n_users(self) -> int:
        return len(self.users)

    def rates(self, xy: np.ndarray, alt_m: np.ndarray | float | None = None) -> np.ndarray:
        """True rates (..., N, M) of UAVs at plane positions (..., M, 2), at ``alt_m`` (..., M)
        above the users (default: the scenario's height)."""
        return np.swapaxes(self.rates_by_uav(xy, alt_m), -1, -2)

    def rates_by_uav(self, xy: np.ndarray, alt_m: np.ndarray | float | None = None) -> np.ndarray:
        """``rates`` laid out UAV-major, (..., M, N): the layout the trainer's core reduces in."""
        xy = np.asarray(xy, dtype=float)
        h = self.height_m if alt_m is None else np.asarray(alt_m, dtype=float)[..., None]
        dx = xy[..., 0, None] - self.users[:, 0]
        dy = xy[..., 1, None] - self.users[:, 1]
        l2 = dx * dx + dy * dy + h * h
        if self.loss_db is None:  # the twin's own steps, so the paper's world is its model to the bit
            return np.log2(1.0 + self.snr_at_l0 * (self.l0_m * self.l0_m / l2) ** (self.theta / 2.0))
        # one log and one exp instead of two non-integer powers: 4x faster, the same gain to rounding
        log_gain = np.log(self.snr_at_l0) - (self.theta / 2.0) * np.log(l2 / (self.l0_m * self.l0_m))
        log_gain -= (np.log(10.0) / 10.0) * bilinear(self.loss_db, self.grid, xy)
        return np.log2(1.0 + np.exp(log_gain))

    def rates_at_ned(self, north_m: float, east_m: float, down_m: float) -> np.ndarray:
        """(N,) what one vehicle at (north, east, down) from its home (the hangar) measures:
        ``rates_by_uav`` for one UAV in the same floating-point steps, with the cell found in
        plain Python (every simulated vehicle asks this once a slot: 150 -> 55 µs, as measured in commit 2bfa815)."""
        x, y = self.hangar_xy_m[0] + east_m, self.hangar_xy_m[1] + north_m
        h = max(-down_m, 0.1)
        dx = x - self.users[:, 0]
        dy = y - self.users[:, 1]
        l2 = dx * dx + dy * dy + h * h
        if self.loss_db is None:
            return np.log2(1.0 + self.snr_at_l0 * (self.l0_m * self.l0_m / l2) ** (self.theta / 2.0))
        (ix, wx), (iy, wy) = _cell(x, self.grid.xs), _cell(y, self.grid.ys)
        c = self.loss_db[:, iy:iy + 2, ix:ix + 2]
        loss = (c[:, 0, 0] * (1 - wx) + c[:, 0, 1] * wx) * (1 - wy) + (c[:, 1, 0] * (1 - wx) + c[:, 1, 1] * wx) * wy
        log_gain = np.log(self.snr_at_l0) - (self.theta / 2.0) * np.log(l2 / (self.l0_m * self.l0_m))
        log_gain -= (np.log(10.0) / 10.0) * loss
        return np.log2(1.0 + np.exp(log_gain))


def _cell(v: float, g: np.ndarray) -> tuple[int, float]:
    """``maps.bilinear``'s cell and weight along one axis, for one position."""
    f = min(max((v - g[0]) / (g[1] - g[0]), 0.0), len(g) - 1.0)
    i = min(int(f), len(g) - 2)
    return i, f - i


def load_world(name_or_path: str | Path, packaged: Path | None = None) -> World:
    return World.of(read_world(name_or_path, packaged))
