"""P̂(K, δ): a smooth model of the physical-space sum rate the DQN reaches after training
with K physical UAVs and twin noise δ, fitted to measured runs.

The model is linear in its coefficients over features of the virtual share v = (M-K)/M and
l = log(1 + δ/δ0):  P̂ = c0 + c1 v + c2 v l + c3 v l² + c4 v² l. With v = 0 (all physical)
δ does nothing, as it must; K may be any real in [0, M], so P̂ is differentiable in both.
A least-squares fit is a pure function of the measurements; the torch twin of ``predict``
lets G take gradients through it.
"""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np
import torch

from mavtwin.errors import ConfigError

DELTA0 = 0.1  # the log's knee: δ well below it is "exact"


def _features(v, l, lib):
    v, l = np.broadcast_arrays(v, l) if lib is np else torch.broadcast_tensors(v, l)
    return lib.stack([v * 0 + 1, v, v * l, v * l * l, v * v * l], -1)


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

    def predict(self, k, delta) -> np.ndarray:
        v = (self.m - np.asarray(k, dtype=float)) / self.m
        l = np.log1p(np.asarray(delta, dtype=float) / DELTA0)
        return _features(v, l, np) @ np.asarray(self.coef)

    def predict_t(self, k: torch.Tensor, delta: torch.Tensor) -> torch.Tensor:
        v = (self.m - k) / self.m
        l = torch.log1p(delta / DELTA0)
        return _features(v, l, torch) @ torch.tensor(self.coef, dtype=k.dtype)

    def save(self, path: str | Path) -> None:
        Path(path).write_text(json.dumps(asdict(self), indent=2) + "\n")

    @classmethod
    def load(cls, path: str | Path) -> Surrogate:
        d = json.loads(Path(path).read_text())
        return cls(d["m"], tuple(d["coef"]), tuple(d["delta_range"]), d["rmse"], d["points"])


def fit(m: int, k: np.ndarray, delta: np.ndarray, perf: np.ndarray, ridge: float = 1e-6) -> Surrogate:
    """Least squares of measured performance ``perf`` at (k, delta) points (one per run)."""
    k, delta, perf = (np.asarray(x, dtype=float) for x in (k, delta, perf))
    if not (len(k) == len(delta) == len(perf)) or len(k) < 5:
        raise ConfigError(f"fit needs at least 5 measured runs of equal-length k, delta, perf; got {len(k)}")
    if ((k < 0) | (k > m)).any() or (delta < 0).any() or not np.isfinite(perf).all():
        raise ConfigError("fit: k must lie in [0, M], delta >= 0 and every performance finite")
    x = _features((m - k) / m, np.log1p(delta / DELTA0), np)
    scale = np.maximum(np.abs(x).max(axis=0), 1e-12)
    xs = x / scale
    c = np.linalg.solve(xs.T @ xs + ridge * np.eye(x.shape[1]), xs.T @ perf) / scale
    res = perf - x @ c
    virtual = delta[k < m]
    span = (float(virtual.min()), float(virtual.max())) if len(virtual) else (0.0, 0.0)
    return Surrogate(m, tuple(float(v) for v in c), span, float(np.sqrt(np.mean(res**2))), len(k))
