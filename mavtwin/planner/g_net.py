"""G: a small network from cost weights to (K, δ), trained without labels by gradient
ascent on the surrogate utility over a distribution of weights (eq.6).

Inputs are the weights as log-ratios to the scenario's own (β by its magnitude), so one
net covers weights from a quarter to four times the reference. K = M sigmoid(a) is relaxed
to [0, M] in training and rounded for use; δ = lo (hi/lo)^sigmoid(b) stays inside the span
the surrogate was fitted on, where it is not an extrapolation.
"""

from __future__ import annotations

import math

import torch
from torch import nn

from mavtwin.model.costs import MeasuredCosts, Weights, planned_utility
from mavtwin.planner.surrogate import Surrogate

SPREAD = math.log(4.0)  # weights drawn from ref * e^U(-SPREAD, SPREAD)


class GNet(nn.Module):
    def __init__(self, ref: Weights, sur: Surrogate, hidden: int = 64) -> None:
        super().__init__()
        self.m = sur.m
        self.register_buffer("ref", torch.tensor(ref.array(), dtype=torch.float64).abs().clamp_min(1e-12))
        lo, hi = sur.delta_range
        self.log_lo, self.log_hi = math.log(max(lo, 1e-3)), math.log(max(hi, lo * 1.001, 1e-3))
        self.net = nn.Sequential(nn.Linear(6, hidden), nn.Tanh(), nn.Linear(hidden, hidden), nn.Tanh(), nn.Linear(hidden, 2)).double()

    def features(self, w: torch.Tensor) -> torch.Tensor:
        return torch.log(w.abs().clamp_min(1e-12) / self.ref) / SPREAD

    def forward(self, w: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """Relaxed (K, δ) for weights (B, 6)."""
        a, b = self.net(self.features(w)).unbind(-1)
        return self.m * torch.sigmoid(a), torch.exp(self.log_lo + (self.log_hi - self.log_lo) * torch.sigmoid(b))

    def choose(self, w: Weights) -> tuple[int, float, float]:
        """(K rounded, δ, K relaxed) for one set of weights."""
        with torch.no_grad():
            k, d = self(torch.tensor(w.array())[None])
        return int(round(float(k[0]))), float(d[0]), float(k[0])


def sample_weights(ref: Weights, n: int, gen: torch.Generator) -> torch.Tensor:
    r = torch.tensor(ref.array(), dtype=torch.float64)
    return r * torch.exp((2 * torch.rand(n, 6, generator=gen, dtype=torch.float64) - 1) * SPREAD)


def train_g(sur: Surrogate, ref: Weights, mc: MeasuredCosts, steps: int = 1500, batch: int = 256, seed: int = 0) -> GNet:
    torch.manual_seed(seed)
    gen = torch.Generator().manual_seed(seed)
    g = GNet(ref, sur)
    opt = torch.optim.Adam(g.parameters(), lr=3e-3)
    scale = abs(ref.eta * sur.predict(sur.m, 0.0)) or 1.0  # U of order 1 for the optimiser
    for _ in range(steps):
        w = sample_weights(ref, batch, gen)
        k, d = g(w)
        u = planned_utility(w, sur.predict_t(k, d), k, d, mc, sur.m)
        loss = -(u / scale).mean()
        opt.zero_grad()
        loss.backward()
        opt.step()
    return g
