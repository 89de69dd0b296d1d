"""P̂(K, δ): a smooth model of the physical-space sum rate the DQN reaches after training
with K physical UAVs and twin noise δ, fitted to measured runs, with its own uncertainty.

The model is linear in its coefficients over features of the virtual share v = (M-K)/M and
l = log(1 + δ/δ0):  P̂ = c0 + c1 v + v (c2 l + c3 l² + c4 l³) + c5 v² l. With v = 0 (all
physical) δ does nothing, as it must; K may be any real in [0, M], so P̂ is differentiable
in both. The cubic in l lets R stay flat over the decades of δ a policy does not feel and
then fall. A least-squares fit is a pure function of the measurements; the torch twin of
``predict`` lets G take gradients through it.

Uncertainty: the fit is repeated on bootstrap resamples of the seeds (a seed's runs stay
together, since they share its random numbers), and ``interval`` gives the 95 % band of
P̂ over those refits. P̂ is trusted only inside the δ span it was fitted on (``inside``).
"""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np
import torch

from mavtwin.errors import ConfigError

DELTA0 = 0.1  # the log's knee: δ well below it is "exact"


def _features(v, l, lib):
    v, l = np.broadcast_arrays(v, l) if lib is np else torch.broadcast_tensors(v, l)
    return lib.stack([v * 0 + 1, v, v * l, v * l * l, v * l * l * l, v * v * l], -1)


def _x(m: int, k, delta) -> np.ndarray:
    return _features((m - np.asarray(k, dtype=float)) / m, np.log1p(np.asarray(delta, dtype=float) / DELTA0), np)


@dataclass(frozen=True)
class Surrogate:
    m: int
    """UAVs in the scenario."""
    coef: tuple[float, ...]
    delta_range: tuple[float, float]
    """The δ span of the measurements: outside it the fit is an extrapolation."""
    rmse: float
    """Root-mean-square residual of the fit, in the units of P (per-slot sum rate)."""
    points: int
    boot: tuple[tuple[float, ...], ...] = field(default=())
    """Coefficients refitted on bootstrap resamples of the seeds (empty: no uncertainty known)."""

    def predict(self, k, delta) -> np.ndarray:
        return _x(self.m, k, delta) @ np.asarray(self.coef)

    def predict_boot(self, k, delta) -> np.ndarray:
        """P̂ under every bootstrap refit: shape (B, *broadcast(k, delta))."""
        if not self.boot:
            raise ConfigError("this surrogate has no bootstrap refits: fit it with seeds to know its uncertainty")
        return np.moveaxis(_x(self.m, k, delta) @ np.asarray(self.boot).T, -1, 0)

    def interval(self, k, delta) -> tuple[np.ndarray, np.ndarray]:
        """The 95 % band of P̂ over the bootstrap refits."""
        b = self.predict_boot(k, delta)
        return np.percentile(b, 2.5, axis=0), np.percentile(b, 97.5, axis=0)

    def inside(self, delta) -> np.ndarray:
        """Whether δ lies in the fitted span (all-physical needs none: any δ is fine at K = M)."""
        lo, hi = self.delta_range
        d = np.asarray(delta, dtype=float)
        return (d >= lo * (1 - 1e-9)) & (d <= hi * (1 + 1e-9))

    def predict_t(self, k: torch.Tensor, delta: torch.Tensor) -> torch.Tensor:
        v = (self.m - k) / self.m
        l = torch.log1p(delta / DELTA0)
        return _features(v, l, torch) @ torch.tensor(self.coef, dtype=k.dtype)

    def save(self, path: str | Path) -> None:
        Path(path).write_text(json.dumps(asdict(self)) + "\n")

    @classmethod
    def load(cls, path: str | Path) -> Surrogate:
        d = json.loads(Path(path).read_text())
        if len(d["coef"]) != 6:
            raise ConfigError(f"{path}: a surrogate of an older model ({len(d['coef'])} coefficients): run 'mavtwin reproduce' again")
        return cls(d["m"], tuple(d["coef"]), tuple(d["delta_range"]), d["rmse"], d["points"],
                   tuple(tuple(b) for b in d.get("boot", ())))


def _solve(x: np.ndarray, perf: np.ndarray, ridge: float) -> np.ndarray:
    scale = np.maximum(np.abs(x).max(axis=0), 1e-12)
    xs = x / scale
    return np.linalg.solve(xs.T @ xs + ridge * np.eye(x.shape[1]), xs.T @ perf) / scale


def fit(m: int, k, delta, perf, seeds=None, n_boot: int = 200, rng_seed: int = 0, ridge: float = 1e-6) -> Surrogate:
    """Least squares of measured performance ``perf`` at (k, delta) points (one per run).
    With ``seeds`` (each run's training seed) the fit is repeated ``n_boot`` times on
    resamples of the seeds, drawn with replacement."""
    k, delta, perf = (np.asarray(x, dtype=float) for x in (k, delta, perf))
    if not (len(k) == len(delta) == len(perf)) or len(k) < 6:
        raise ConfigError(f"fit needs at least 6 measured runs of equal-length k, delta, perf; got {len(k)}")
    if ((k < 0) | (k > m)).any() or (delta < 0).any() or not np.isfinite(perf).all():
        raise ConfigError("fit: k must lie in [0, M], delta >= 0 and every performance finite")
    x = _x(m, k, delta)
    c = _solve(x, perf, ridge)
    res = perf - x @ c
    virtual = delta[k < m]
    span = (float(virtual.min()), float(virtual.max())) if len(virtual) else (0.0, 0.0)
    boot: list[tuple[float, ...]] = []
    if seeds is not None:
        seeds = np.asarray(seeds)
        if len(seeds) != len(k):
            raise ConfigError(f"fit: {len(seeds)} seeds for {len(k)} runs")
        ids = np.unique(seeds)
        rows = {s: np.flatnonzero(seeds == s) for s in ids}
        rng = np.random.default_rng(rng_seed)
        for _ in range(n_boot if len(ids) > 1 else 0):
            pick = np.concatenate([rows[s] for s in rng.choice(ids, len(ids))])
            boot.append(tuple(float(v) for v in _solve(x[pick], perf[pick], ridge)))
    return Surrogate(m, tuple(float(v) for v in c), span, float(np.sqrt(np.mean(res**2))), len(k), tuple(boot))
