"""Loss maps of the true world: per user, the extra loss (dB) of a link to a UAV at each
point of a grid over the area. Pure functions of the spec; numpy only.

- Shadowing: a Gaussian field per user over the UAV's position, unit variance, covariance
  exp(-d / correlation), drawn exactly by circulant embedding on a padded grid (the
  convolution of white noise with the kernel's square root, by FFT).
- Blockers: a link loses a blocker's ``loss_db`` when the segment from its user to the UAV
  crosses the rectangle in the plane (Liang-Barsky clipping).
- Per-user gain offsets lower (or raise) every link of that user alike.
Between grid points the loss is bilinear: that interpolation is part of the world's
definition, so the simulator and the in-process stand-in compute the same truth.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .spec import Blocker, WorldSpec


@dataclass(frozen=True)
class Grid:
    xs: np.ndarray
    ys: np.ndarray

    @classmethod
    def over(cls, size_m: tuple[float, float], step_m: float) -> Grid:
        nx, ny = (max(2, int(np.ceil(s / step_m)) + 1) for s in size_m)
        return cls(np.linspace(0.0, size_m[0], nx), np.linspace(0.0, size_m[1], ny))

    def points(self) -> np.ndarray:
        """(ny, nx, 2) the grid's (x, y)."""
        gx, gy = np.meshgrid(self.xs, self.ys)
        return np.stack([gx, gy], -1)


def shadowing(n_users: int, grid: Grid, correlation_m: float, rng: np.random.Generator) -> np.ndarray:
    """(N, ny, nx) unit-variance fields with covariance exp(-d / correlation_m)."""
    ny, nx = len(grid.ys), len(grid.xs)
    dx, dy = grid.xs[1] - grid.xs[0], grid.ys[1] - grid.ys[0]
    pad = int(np.ceil(6 * correlation_m / min(dx, dy)))  # the kernel is ~0 past 6 lengths: no wrap-around
    px, py = (1 << int(np.ceil(np.log2(n + pad))) for n in (nx, ny))
    kx = np.minimum(np.arange(px), px - np.arange(px)) * dx
    ky = np.minimum(np.arange(py), py - np.arange(py)) * dy
    kernel = np.exp(-np.hypot(ky[:, None], kx[None, :]) / correlation_m)
    root = np.sqrt(np.clip(np.fft.rfft2(kernel).real, 0.0, None))
    white = rng.standard_normal((n_users, py, px))
    field = np.fft.irfft2(np.fft.rfft2(white) * root, s=(py, px))
    return field[:, :ny, :nx]


def crosses(users: np.ndarray, points: np.ndarray, b: Blocker) -> np.ndarray:
    """(N, ...) whether the segment user -> point crosses the rectangle ``b`` (points (..., 2))."""
    ux, uy = (users[:, i].reshape(-1, *([1] * (points.ndim - 1))) for i in (0, 1))
    dx, dy = points[..., 0] - ux, points[..., 1] - uy
    t0 = np.zeros(np.broadcast_shapes(dx.shape, ux.shape))
    t1 = np.ones_like(t0)
    ok = np.ones(t0.shape, dtype=bool)
    with np.errstate(divide="ignore", invalid="ignore"):
        for p, q in ((-dx, ux - b.x0_m), (dx, b.x1_m - ux), (-dy, uy - b.y0_m), (dy, b.y1_m - uy)):
            p, q = np.broadcast_to(p, t0.shape), np.broadcast_to(q, t0.shape)
            ok &= ~((p == 0) & (q < 0))
            t = q / p
            t0 = np.where(p < 0, np.maximum(t0, t), t0)
            t1 = np.where(p > 0, np.minimum(t1, t), t1)
    return ok & (t0 <= t1)


def loss_maps(spec: WorldSpec, users: np.ndarray, grid: Grid) -> np.ndarray | None:
    """(N, ny, nx) extra loss in dB at each grid point, or None where the world adds none."""
    n = len(users)
    loss = np.zeros((n, len(grid.ys), len(grid.xs)))
    rng = np.random.default_rng([spec.seed, 0x57])
    if spec.shadowing_db > 0:
        loss += spec.shadowing_db * shadowing(n, grid, spec.correlation_m, rng)
    pts = grid.points()
    for b in spec.blockers:
        loss += b.loss_db * crosses(users, pts, b)
    if spec.user_gain_db:
        loss -= np.asarray(spec.user_gain_db)[:, None, None]
    if spec.user_gain_std_db > 0:
        loss -= spec.user_gain_std_db * np.random.default_rng([spec.seed, 0x6A]).standard_normal(n)[:, None, None]
    return loss if np.any(loss) else None


def bilinear(maps: np.ndarray, grid: Grid, xy: np.ndarray) -> np.ndarray:
    """The maps (N, ny, nx) at UAV positions (..., M, 2) -> (..., M, N), clipped to the area."""
    def axis(v, g):
        f = np.clip((v - g[0]) / (g[1] - g[0]), 0.0, len(g) - 1.0)
        i = np.minimum(f.astype(np.intp), len(g) - 2)
        return i, f - i

    ix, wx = axis(xy[..., 0], grid.xs)
    iy, wy = axis(xy[..., 1], grid.ys)
    v00, v01 = maps[:, iy, ix], maps[:, iy, ix + 1]  # (N, ..., M)
    v10, v11 = maps[:, iy + 1, ix], maps[:, iy + 1, ix + 1]
    out = (v00 * (1 - wx) + v01 * wx) * (1 - wy) + (v10 * (1 - wx) + v11 * wx) * wy
    return np.moveaxis(out, 0, -1)
