"""Network utility of a (K, δ) choice (eq.6), written once for numpy and torch alike.

U = η P(K, δ) - [K < M] α e^{βδ} - ζ K - w_kB kB(K) - w_kJ kJ(K)

An all-physical fleet (K = M) needs no twin, so it pays no twin cost; relaxed K pays
min(1, M - K) of it, which is continuous. The measured terms are what training with K
physical UAVs costs: per physical UAV, the sync traffic and battery energy that a MAVLink
training run measured (``MeasuredCosts``), times K.
"""

from __future__ import annotations

from dataclasses import astuple, dataclass, replace

import numpy as np
import torch

NAMES = ("eta", "alpha", "beta", "zeta", "per_kbyte", "per_kjoule")


@dataclass(frozen=True)
class Weights:
    eta: float
    alpha: float
    beta: float
    zeta: float
    per_kbyte: float
    per_kjoule: float

    def __post_init__(self) -> None:
        if not self.beta < 0:
            raise ValueError(f"beta must be < 0 (a noisier twin is cheaper), got {self.beta}")
        for n in NAMES:
            v = getattr(self, n)
            if n != "beta" and not (v >= 0 and np.isfinite(v)):
                raise ValueError(f"cost weight {n} must be a finite number >= 0, got {v}")

    @classmethod
    def of(cls, costs, **overrides) -> Weights:
        """From a scenario's ``Costs``, with overrides."""
        return replace(cls(*(getattr(costs, n) for n in NAMES)), **overrides)

    def array(self) -> np.ndarray:
        return np.array(astuple(self), dtype=float)


@dataclass(frozen=True)
class MeasuredCosts:
    kbyte_per_uav: float
    """Sync traffic per physical UAV over one training run, kB."""
    kjoule_per_uav: float
    """Battery energy per physical UAV over one training run, kJ."""


def utility(w, perf, k, delta, mc: MeasuredCosts, m: int):
    """``w``: (..., 6) weights in NAMES order (array or tensor); the rest broadcast."""
    lib = torch if isinstance(perf, torch.Tensor) else np
    eta, alpha, beta, zeta, wkb, wkj = (w[..., i] for i in range(6))
    has_twin = lib.clip(m - k, 0.0, 1.0)
    return (eta * perf - has_twin * alpha * lib.exp(beta * delta) - zeta * k
            - wkb * mc.kbyte_per_uav * k - wkj * mc.kjoule_per_uav * k)
